# Two commands for a new user: `make run` and `make test`. Each builds .venv from
# pyproject.toml when it is missing or older than pyproject.toml.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
SCENARIO ?= scenarios/paper-3.1-rotating.yaml
OUT ?= results/paper-3.1-rotating.h5
export NUMBA_CACHE_DIR ?= $(CURDIR)/.numba_cache

.PHONY: run test test-all bench paper clean venv

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

venv: $(STAMP)

run: $(STAMP)
	$(BIN)/rins run $(SCENARIO) -o $(OUT) --force

# the test files are spread over the cores (pytest-xdist); `pytest tests/...` alone runs serially
test: $(STAMP)
	$(BIN)/python -m pytest -q -n auto --dist loadfile

test-all: $(STAMP)
	$(BIN)/python -m pytest -q -n auto --dist loadfile -m ''

bench: $(STAMP)
	$(BIN)/python -m tools.bench

paper: $(STAMP)
	$(BIN)/python -m tools.reproduce_paper

clean:
	rm -rf $(VENV) .numba_cache build *.egg-info
