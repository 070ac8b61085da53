PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
BENCH_STAMP := $(VENV)/.installed-bench

.PHONY: demo test bench lint schemas screenshot clean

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

# A PNG of each shipped session's trace in rerun's web viewer, under headless Chromium (Debian's
# `chromium` package; playwright drives it, no browser download). Not part of `make test`.
SHOTS := membrane_peel skull_path_tracing surface_following sinus_forbidden_region
screenshot: $(STAMP)
	@test -x /usr/bin/chromium || { echo "needs Debian's chromium: apt-get install -y chromium"; exit 1; }
	$(BIN)/pip install --quiet -e '.[dev,screenshot]'
	@for session in $(SHOTS); do \
		$(BIN)/teleop run configs/sessions/$$session.yaml --trace out/$$session.rrd > /dev/null && \
		$(BIN)/python benchmarks/screenshot_trace.py out/$$session.rrd docs/images/$${session}_trace.png \
		|| exit 1; \
	done

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

clean:
	rm -rf $(VENV) out .pytest_cache .hypothesis
