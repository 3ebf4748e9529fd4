# All set-up on a fresh machine: `make demo` runs the main job, `make test` runs the tests.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin

.PHONY: demo test install install-test benchmark clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --upgrade pip

install: $(BIN)/python
	$(BIN)/pip install -e .

install-test: $(BIN)/python
	$(BIN)/pip install -e '.[test]'

demo: install
	$(BIN)/rangetrack demo

test: install-test
	$(BIN)/python -m pytest -q

benchmark: install
	$(BIN)/python benchmarks/bench_tracker.py

clean:
	rm -rf $(VENV) build *.egg-info src/*.egg-info
