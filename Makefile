# Two commands on a fresh machine: `make demo` and `make test`. Each creates .venv when missing.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: demo test bench venv clean foxglove

$(STAMP): requirements.txt constraints.txt $(wildcard src/*/setup.py)
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check -c constraints.txt -r requirements.txt
	@# compile the plant's integrator once (numba caches it), not inside a node's start-up
	$(PY) -c "from pa10_sim.substeps import compile_ahead; compile_ahead()"
	@touch $(STAMP)

venv: $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/pa10 demo

test: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/mypy
	$(PY) -m pytest

bench: $(STAMP)
	$(PY) bench/run_all.py

# Foxglove's own MCAP and ROS 2 message libraries, for tools/foxglove/check_bag.mjs and the tests
# that read our bags with them (tests/pa10_bringup/test_foxglove_reads_bags.py; skipped without).
FOXGLOVE := tools/foxglove
foxglove: $(FOXGLOVE)/node_modules/.package-lock.json

$(FOXGLOVE)/node_modules/.package-lock.json: $(FOXGLOVE)/package-lock.json
	npm ci --prefix $(FOXGLOVE) --no-audit --no-fund --loglevel=error

include mk/ament.mk

clean:
	rm -rf $(VENV) build .pytest_cache $(FOXGLOVE)/node_modules
