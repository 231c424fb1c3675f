# Two entry points: `make reproduce` and `make test`. Both create .venv from the pinned
# requirements.lock when it is missing or older than the lock, then run.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
PYTEST_ARGS ?=

.PHONY: venv reproduce test test-fast bench data clean-venv

$(STAMP): requirements.lock pyproject.toml
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -r requirements.lock
	$(BIN)/python -m pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation -e .
	@touch $@

venv: $(STAMP)

reproduce: $(STAMP)
	$(BIN)/repro run experiment=paper_tables

test: $(STAMP)
	$(BIN)/python -m pytest $(PYTEST_ARGS)

test-fast: $(STAMP)
	$(BIN)/python -m pytest -m "not slow" $(PYTEST_ARGS)

bench: $(STAMP)
	$(BIN)/python benchmarks/run_all.py

# The reference dataset: manifest committed, table regenerated here (git-ignored).
data: $(STAMP)
	$(BIN)/repro generate hydra.run.dir=data/synthetic/default

clean-venv:
	rm -rf $(VENV)
