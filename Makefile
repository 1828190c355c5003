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
	$(PY) -m pip install --quiet -e ".[test,bench,sweep]"
	touch $(STAMP)

install: $(STAMP)

# lint-imports checks the layer contract of pyproject.toml ([tool.importlinter]) before the tests run;
# pytest runs the tests and the doctests of src/vsmlab (testpaths and addopts in pyproject.toml).
test: $(STAMP)
	$(VENV)/bin/lint-imports
	$(PY) -m pytest -q

reproduce: $(STAMP)
	$(VENV)/bin/vsmlab reproduce --output $(OUT)

bench: $(STAMP)
	$(PY) bench/run.py

clean:
	rm -rf $(VENV) $(OUT) .pytest_cache build dist src/*.egg-info
