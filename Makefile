# Two entry points: `make reproduce` and `make test`. Both create .venv from the pinned
# requirements.lock when it is missing or older than the lock, then run.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
MACROS := $(VENV)/.robosuite-macros
PYTEST_ARGS ?=

.PHONY: venv reproduce test test-fast bench clean-venv

$(STAMP): requirements.lock pyproject.toml
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -r requirements.lock
	$(BIN)/python -m pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation -e .
	@touch $@

# robosuite's private macro file (robosuite/macros_private.py), which robosuite's import looks
# for and warns about on every import when missing; never overwrites an existing one.
$(MACROS): $(STAMP)
	$(BIN)/python -m repro.robosuite_setup
	@touch $@

venv: $(MACROS)

reproduce: $(MACROS)
	$(BIN)/repro run experiment=paper_tables

test: $(MACROS)
	$(BIN)/python -m pytest $(PYTEST_ARGS)

test-fast: $(MACROS)
	$(BIN)/python -m pytest -m "not slow" $(PYTEST_ARGS)

bench: $(MACROS)
	$(BIN)/python benchmarks/run_all.py

clean-venv:
	rm -rf $(VENV)
