# Two commands: `make demo` and `make test`. Both bootstrap .venv on first use;
# the install is redone only when pyproject.toml changes.
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: demo test bench-quick clean

$(PY):
	python3 -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip

$(STAMP): pyproject.toml | $(PY)
	$(PY) -m pip install --quiet -e '.[thermal,test]'
	touch $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/seacam demo

test: $(STAMP)
	$(PY) -m pytest -n 2 -q tests

clean:
	rm -rf $(VENV) build src/*.egg-info
