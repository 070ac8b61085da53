PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
BENCH_STAMP := $(VENV)/.installed-bench

.PHONY: demo test bench lint schemas clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)

# Reinstall only when the project's metadata changed.
$(STAMP): pyproject.toml | $(BIN)/python
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[dev]'
	touch $(STAMP)

# The benchmarks also compare against Pink (the bench extra).
$(BENCH_STAMP): pyproject.toml $(STAMP)
	$(BIN)/pip install --quiet -e '.[dev,bench]'
	touch $(BENCH_STAMP)

demo: $(STAMP)
	$(BIN)/teleop run configs/sessions/membrane_peel.yaml --trace out/membrane_peel.rrd
	$(BIN)/teleop report out/membrane_peel.rrd

test: $(STAMP)
	$(BIN)/python -m pytest

bench: $(BENCH_STAMP)
	@for script in benchmarks/bench_*.py; do $(BIN)/python $$script; done

# The config files' JSON Schemas, generated from the readers (tests/test_schema.py checks that
# the committed files are what `teleop schema` prints).
schemas: $(STAMP)
	$(BIN)/teleop schema session > configs/schemas/session.schema.json
	$(BIN)/teleop schema fixtures > configs/schemas/fixtures.schema.json

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

clean:
	rm -rf $(VENV) out .pytest_cache .hypothesis
