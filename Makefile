# Two commands on a fresh machine: `make demo` and `make test`. Each creates .venv when missing.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: demo test bench venv clean foxglove bytecode

$(STAMP): requirements.txt constraints.txt $(wildcard src/*/setup.py)
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check -c constraints.txt -r requirements.txt
	@# compile the plant's integrator and the batched laws once (numba caches them), not inside a
	@# node's start-up or a test
	$(PY) -c "from pa10_sim.substeps import compile_ahead; compile_ahead()"
	$(PY) -c "from pa10_controllers.law_kernel import compile_ahead; compile_ahead()"
	@touch $(STAMP)

# The project's bytecode, written once: the sources are editable installs, which pip does not
# compile, and where PYTHONDONTWRITEBYTECODE is set (as on these machines) Python recompiles them in
# every process it starts (the suite and a graph start hundreds; ~0.2 s each). compileall only
# rewrites what changed, so it runs at every target.
bytecode: $(STAMP)
	@$(PY) -m compileall -q src >/dev/null

venv: $(STAMP) bytecode

demo: $(STAMP) bytecode
	$(VENV)/bin/pa10 demo

# The tests marked `parallel` (pure computation) on every core, then the others one at a time: the
# graph and process tests measure timing and start processes of their own (tests/conftest.py).
test: $(STAMP) bytecode
	$(VENV)/bin/ruff check .
	$(VENV)/bin/mypy
	$(PY) -m pytest -m parallel -n logical --dist worksteal
	$(PY) -m pytest -m "not parallel"

bench: $(STAMP) bytecode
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
