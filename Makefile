# Two commands set hdgis up on a fresh machine: `make demo` and `make test`.
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
DEMO   := build/demo

.PHONY: env demo test bench clean

# The environment is rebuilt whenever pyproject.toml changes.
env: $(VENV)/.installed
$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q -e '.[dev]'
	touch $@

demo: env
	mkdir -p $(DEMO)
	$(BIN)/hdgis xodr2gpkg sample_data/town.xodr -o $(DEMO)/town.gpkg --overwrite
	$(BIN)/hdgis info $(DEMO)/town.gpkg

test: env
	$(BIN)/python -m pytest -q

bench: env
	$(BIN)/python bench/xodr_bench.py

clean:
	rm -rf build $(VENV) .pytest_cache
