# fsjf developer entry points.  Each target builds .venv when it is missing;
# the stamp file makes a second run reinstall nothing unless pyproject.toml changed.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.fsjf-installed

.PHONY: demo test lint urdf clean

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test,robots,distributed]'
	touch $(STAMP)

demo: $(STAMP)
	$(PY) scripts/demo.py

test: $(STAMP)
	.ci/install-browser.sh
	$(PY) -m ruff check .
	$(PY) -m pytest -q

lint: $(STAMP)
	$(PY) -m ruff check .

urdf: $(STAMP)
	$(VENV)/bin/fsjf urdf

clean:
	rm -rf $(VENV) build *.egg-info
