# One-command set-up: every target creates .venv and installs vsmlab into it when needed.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed-stamp
OUT ?= out
# pytest-xdist's workers for make test: one per core (auto); TEST_WORKERS=0 runs the suite in one process
TEST_WORKERS ?= auto

.PHONY: test reproduce bench verify clean install docs

$(PY):
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip

$(STAMP): $(PY) pyproject.toml
	$(PY) -m pip install --quiet -e ".[test,bench,sweep,explore,docs,synthesis]"
	@# compile the Numba kernels of the certified optimiser once (about 20-25 s) into their cache, so that the
	@# first command does not pay for it
	$(PY) -c "from vsmlab.analysis.certified import load_kernels; load_kernels()"
	touch $(STAMP)

install: $(STAMP)

# lint-imports checks the layer contracts of pyproject.toml ([tool.importlinter]) before anything else runs;
# then the doctests (the Examples sections of src/vsmlab) and the test suite, a file per worker (--dist loadfile:
# a module's fixtures, such as the report's, are built once).  On the 2-core machine the suite took 734 s in one
# process and 347 s on two workers, which keeps CI (with its set-up) under its 15 minutes.
test: $(STAMP)
	$(VENV)/bin/lint-imports
	$(PY) -m pytest -q src/vsmlab
	$(PY) -m pytest -q -n $(TEST_WORKERS) --dist loadfile tests

reproduce: $(STAMP)
	$(VENV)/bin/vsmlab reproduce --output $(OUT)

bench: $(STAMP)
	$(PY) bench/run.py

# The certified optimiser against brute force on 10^4 random feasible poses per case (issue 11), and the four
# control ranges likewise per case and quantity (issue 23); make test runs the same tests on fewer poses
# (1000 per case for ln det; tests/analysis/test_directional_bulk.py says how many for the control ranges).
# ln det takes about 14 min on 2 cores; the control ranges' 68 pairs at 10^4 some 20 min more (1205 s at
# b956778, most of it the brute force of the 2- and 3-D control spaces); one pair: -k, or its test id. A
# platform's control ranges (tests/analysis/test_platform_control.py: 10^4 poses per 1-D case, 200 for the 2-D one)
# add some minutes.
verify: $(STAMP)
	VSMLAB_BULK_POSES=10000 $(PY) -m pytest -q -s tests/analysis/test_certified_bulk.py tests/analysis/test_directional_bulk.py tests/analysis/test_platform_control.py

# The documentation site (issue 26) into docs/_build/html: Sphinx, the PyData theme, numpydoc, sphinx-gallery
# (examples/gallery/ runs), offline.  Always from scratch, so every example and every executed block of the user
# guide runs; then the guide's doctest blocks (-b doctest, reusing the doctrees).  Warnings are errors; the
# HTML build checks every internal link (docs/conf.py).  About 2 minutes on 2 cores.
docs: $(STAMP)
	rm -rf docs/_build docs/gallery
	$(PY) -m sphinx -b html -W --keep-going -q -d docs/_build/doctrees docs docs/_build/html
	$(PY) -m sphinx -b doctest -W --keep-going -q -d docs/_build/doctrees docs docs/_build/doctest
	@tail -n 4 docs/_build/doctest/output.txt
	@echo "docs: docs/_build/html/index.html"

clean:
	rm -rf $(VENV) $(OUT) .pytest_cache build dist src/*.egg-info
