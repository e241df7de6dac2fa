# spotgrasp: `make install` sets everything up, `make test` runs the tests, `make demo` runs the
# default scene and records it, `make bench` measures.
PYTHON ?= python3.11
VENV ?= .venv
BIN := $(VENV)/bin

.PHONY: install test demo bench lint format clean

install: $(BIN)/spotgrasp

$(BIN)/spotgrasp: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --editable '.[dev]'
	touch $@

test: install
	$(BIN)/python -m pytest -q

demo: install
	$(BIN)/spotgrasp scene --scene configs/scene.yaml --duration 6 --record runs/demo.rrd

bench: install
	$(BIN)/spotgrasp bench sim --out bench/results

lint: install
	$(BIN)/ruff check src tests
	$(BIN)/ruff format --check src tests

format: install
	$(BIN)/ruff format src tests
	$(BIN)/ruff check --fix src tests

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache src/*.egg-info
