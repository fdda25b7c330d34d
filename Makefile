# The two commands: `make repro` (the whole study) and `make test`.
# Both create .venv when missing, install environment.txt and the package, and register
# the venv's Jupyter kernel ("dpmpbkit") that the pipeline's notebooks run in.
SHELL := /bin/bash
VENV := .venv
PY := $(VENV)/bin/python
# make repro JOBS=1: one stage at a time; 2: two stages at a time (tools/repro.py);
# RECORD=1: after a run of every stage, their times into metrics/pipeline_times.json and the README
JOBS ?= 2
STAMP := $(VENV)/.dpmpbkit-installed
export PATH := $(CURDIR)/$(VENV)/bin:$(PATH)
# this working copy's code first, whatever folder the shared venv's editable install points to
export PYTHONPATH := $(CURDIR)/src
export MPLBACKEND := Agg

.PHONY: setup repro test bench plots verify clean-venv

$(STAMP): environment.txt pyproject.toml
	@test -x $(PY) || python3 -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check -r environment.txt
	$(PY) -m pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation -e .
	$(PY) -m ipykernel install --sys-prefix --name dpmpbkit --display-name "Python (dpmpbkit)" >/dev/null
	$(PY) -m dpmpbkit compile  # the numba kernels, once, into their disk cache
	@touch $(STAMP)

setup: $(STAMP)

repro: setup
	$(PY) tools/repro.py --jobs $(JOBS) $(if $(RECORD),--record)
	@echo
	@echo "Figures:            figures/"
	@ls figures/*.png figures/*.gif
	@echo "Metrics:            metrics/ (dvc metrics show)"
	@ls metrics/*.json
	@echo "Executed notebooks: outputs/notebooks/ (08_summary: the study at a glance)"
	@echo
	@dvc metrics show metrics/summary.json
	@echo
	@# the reproduction check, its verdict last; informative here (make verify fails on FAILED)
	-@$(PY) -m dpmpbkit verify

verify: setup
	$(PY) -m dpmpbkit verify

plots: setup
	tools/offline_plots.sh

test: setup
	pytest -n $(JOBS) --dist loadfile  # each test file on one worker (pytest-xdist)

bench: setup
	$(PY) -m dpmpbkit.bench sim control kernels

clean-venv:
	rm -rf $(VENV)
