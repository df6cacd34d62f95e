"""Monte Carlo runs and parameter sweeps of a scenario (``rins sweep``, docs/sweep.md).

* ``runner``: one run reduced to its summary row (``run_one``) and the backends that run
  many (this process, local processes, a Dask cluster);
* ``journal``: ``SWEEP.h5.partial/``, one file per finished run, for resuming;
* ``stats``: the spread over the Monte Carlo runs and the linear covariance beside it, and
  the printed summary table;
* ``output``: the SWEEP.h5 layout, assembled from the journal, and its reader;
* ``points``: the scenario of each grid point and of each run;
* ``plot``: the figures of ``rins plot SWEEP.h5``.

The command is ``rins.commands.sweep``.

The sweep block itself is read in ``rins.config.sweep``.
"""
