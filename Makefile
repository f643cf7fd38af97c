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
	$(BIN)/pip install -q -e '.[dev,all]'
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
	# learn from those labels, then label the scan without the map (a small training run)
	$(BIN)/hdgis train hdgis/data/models/demo.toml -o $(DEMO)/context.pt --no-progress
	$(BIN)/hdgis predict sample_data/town_scan.laz -o $(DEMO)/town_predicted.laz --model $(DEMO)/context.pt \
		--no-progress --overwrite
	$(BIN)/hdgis evaluate $(DEMO)/town_predicted.laz --truth truth --remap thesis9
	$(BIN)/hdgis render $(DEMO)/town_labelled.laz -o $(DEMO)/report/labels_transferred.png --by class_id \
		--title "labels transferred from the map" --overwrite
	$(BIN)/hdgis render $(DEMO)/town_predicted.laz -o $(DEMO)/report/labels_predicted.png --by class_id \
		--title "labels predicted without the map" --overwrite
	@echo "demo outputs in $(DEMO)/ (the annotation report: $(DEMO)/report/index.html;"
	@echo "  transferred beside predicted labels: $(DEMO)/report/labels_transferred.png, labels_predicted.png)"

test: env
	$(BIN)/python -m pytest -q

bench: env
	$(BIN)/python bench/xodr_bench.py
	$(BIN)/python bench/synth_bench.py
	$(BIN)/python bench/pdal_reference.py
	$(BIN)/python bench/learn_acceptance.py
	$(BIN)/python bench/learn_bench.py

clean:
	rm -rf build $(VENV) .pytest_cache
