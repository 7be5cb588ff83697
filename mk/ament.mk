# The venv as an ament prefix (issue 13): after the editable installs, `make` writes the ament index
# entries `ros2 pkg list`, `ros2 run` and `ros2 launch` look for (mk/ament_prefix.py says which),
# derived from src/*/package.xml and the installed entry points. Included by the Makefile after
# VENV, PY and STAMP are defined; adds itself as a prerequisite of venv, demo and test.
AMENT_STAMP := $(VENV)/.ament_prefix
AMENT_INPUTS := mk/ament_prefix.py $(wildcard src/*/package.xml src/*/setup.py src/*/launch src/*/launch/*)

$(AMENT_STAMP): $(STAMP) $(AMENT_INPUTS)
	$(PY) mk/ament_prefix.py --venv $(VENV) --src src
	@touch $(AMENT_STAMP)

.PHONY: ament
ament: $(AMENT_STAMP)

venv demo test: $(AMENT_STAMP)

# `make` alone: the installs and the ament prefix (before: the installs only).
.DEFAULT_GOAL := venv
