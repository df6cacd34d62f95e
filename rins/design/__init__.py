"""The scheme designer (``rins design``, docs/design.md): the families of schemes within a
table's limits, the linear theory of an error budget under each, the search and its Monte
Carlo confirmation, DESIGN.h5."""
