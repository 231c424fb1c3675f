# Two entry points: `make reproduce` and `make test`. Both create .venv from the pinned
# requirements.lock when it is missing or older than the lock, then run.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
PYTEST_ARGS ?=

# The default reproduction and its committed report (reports/$(REPORT_NAME)/).
EXPERIMENT  ?= paper_tables
REPORT_NAME ?= $(EXPERIMENT)
REPRO_RUN   := outputs/reproduce/$(REPORT_NAME)
# experiment=<name> only once conf/experiment/<name>.yaml exists (until then: the defaults).
EXPERIMENT_OVERRIDE = $(if $(wildcard conf/experiment/$(EXPERIMENT).yaml),experiment=$(EXPERIMENT))

.PHONY: venv reproduce report-check chromium test test-fast bench data clean-venv

$(STAMP): requirements.lock pyproject.toml
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -r requirements.lock
	$(BIN)/python -m pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation -e .
	@touch $@

venv: $(STAMP)

reproduce: $(STAMP)
	rm -rf $(REPRO_RUN)
	$(BIN)/repro run $(EXPERIMENT_OVERRIDE) hydra.run.dir=$(REPRO_RUN)
	$(BIN)/repro report $(REPRO_RUN) --out reports/$(REPORT_NAME) --snapshot

# Debian's Chromium for the browser check of the report (CI runs as root on Debian).
chromium:
	@command -v chromium >/dev/null 2>&1 || command -v chromium-browser >/dev/null 2>&1 || \
	  { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium; }

# Open the committed report in headless Chromium: no console errors, no failed or network
# requests, every figure decodes, the first screen is not blank.
report-check: $(STAMP) chromium
	@mkdir -p outputs
	$(BIN)/python -m repro.report.browser reports/$(REPORT_NAME)/index.html --screenshot outputs/report-first-screen.png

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
