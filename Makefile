# fsjf developer entry points.  Each target builds .venv when it is missing;
# the stamp file makes a second run reinstall nothing unless pyproject.toml changed.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.fsjf-installed

.PHONY: demo test test-slow test-all lint docs results urdf clean

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test,robots,distributed,docs]'
	touch $(STAMP)

demo: $(STAMP)
	$(PY) scripts/demo.py

test: $(STAMP)
	$(PY) -m ruff check .
	$(PY) -m ruff format --check .
	$(PY) -m pytest -q -n auto --dist worksteal -m "not slow"

# the browser tests and long runs left out of `make test`; .ci/run runs them after it
test-slow: $(STAMP)
	.ci/install-browser.sh
	$(PY) -m pytest -q -n auto --dist loadfile -m slow || test $$? -eq 5  # 5: no test is marked slow

test-all: test test-slow

# the documentation site, into site/; strict: a broken link or a warning fails the build.
# NO_MKDOCS_2_WARNING: mkdocs-material 9.7+ prints a banner at every build that it reaches end
# of life on 2027-05-05 (its successor is Zensical); a notice about the tool, not our docs
docs: $(STAMP)
	NO_MKDOCS_2_WARNING=1 $(VENV)/bin/mkdocs build --strict --site-dir site

# regenerates docs/results/ from real runs (scripts/results.py)
results: $(STAMP)
	$(PY) scripts/results.py

lint: $(STAMP)
	$(PY) -m ruff check .
	$(PY) -m ruff format --check .

urdf: $(STAMP)
	$(VENV)/bin/fsjf urdf

clean:
	rm -rf $(VENV) build site *.egg-info
