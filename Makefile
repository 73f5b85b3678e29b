# Two commands set everything up on a fresh machine:
#   make demo   -- virtual environment, install, side-by-side ISPH / delta-ISPH demo
#   make test   -- virtual environment, install with test extras, all tests + notebooks
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
export MPLBACKEND := Agg

.PHONY: demo test clean

$(VENV)/.installed-test: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e ".[test,notebooks]"
	touch $@

demo: $(VENV)/.installed-test
	$(PY) -m isph_teach.studies.demo --out demo-output

test: $(VENV)/.installed-test
	$(PY) -m pytest tests
	ISPH_TEACH_STATIC=1 $(PY) -m pytest --nbval-lax --nbval-sanitize-with notebooks/sanitize.cfg -p no:cacheprovider notebooks

clean:
	rm -rf $(VENV) demo-output runs
