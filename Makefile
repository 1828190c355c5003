# One-command set-up: every target creates .venv and installs vsmlab into it when needed.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed-stamp
OUT ?= out

.PHONY: test reproduce bench clean install

$(PY):
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip

$(STAMP): $(PY) pyproject.toml
	$(PY) -m pip install --quiet -e ".[test,bench,sweep,explore]"
	touch $(STAMP)

install: $(STAMP)

# lint-imports checks the layer contracts of pyproject.toml ([tool.importlinter]) before anything else runs;
# then the doctests (the Examples sections of src/vsmlab) and the test suite.
test: $(STAMP)
	$(VENV)/bin/lint-imports
	$(PY) -m pytest -q src/vsmlab
	$(PY) -m pytest -q tests

reproduce: $(STAMP)
	$(VENV)/bin/vsmlab reproduce --output $(OUT)

bench: $(STAMP)
	$(PY) bench/run.py

clean:
	rm -rf $(VENV) $(OUT) .pytest_cache build dist src/*.egg-info
