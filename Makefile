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
	$(BIN)/hdgis synth $(DEMO)/town.gpkg -o $(DEMO)/town_synth.laz --density 100 --overwrite
	$(BIN)/hdgis render sample_data/town_scan.laz -o $(DEMO)/town_scan.png --by truth --overwrite
	$(BIN)/hdgis render $(DEMO)/town_synth.laz -o $(DEMO)/town_synth.png --overwrite
	$(BIN)/hdgis annotate sample_data/town.xodr sample_data/town_scan.laz -o $(DEMO)/town_labelled.laz \
		--report $(DEMO)/report --overwrite
	@echo "demo outputs in $(DEMO)/ (the annotation report: $(DEMO)/report/index.html)"

test: env
	$(BIN)/python -m pytest -q

bench: env
	$(BIN)/python bench/xodr_bench.py
	$(BIN)/python bench/synth_bench.py
	$(BIN)/python bench/pdal_reference.py

clean:
	rm -rf build $(VENV) .pytest_cache
