# The two commands of README.md. Both set everything up first (idempotent).
VENV := .venv

.PHONY: setup demo test
setup:
	./deploy/setup.sh

# The main job on the default world, with chair sim's defaults (the
# language method at full fidelity).
demo: setup
	$(VENV)/bin/chair sim "go to the kitchen that is down the hallway"

test: setup
	$(VENV)/bin/python -m pytest
