# Two commands: `make run` starts the study server (console, tablet, simulated robot), `make test` runs the whole suite.
PYTHON ?= python3.11
# e.g. VENV_FLAGS=--system-site-packages over ROS 2's Python, so the sourced rclpy is importable
VENV_FLAGS ?=
VENV := .venv
BIN := $(VENV)/bin

.PHONY: run test lint bench clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV_FLAGS) $(VENV)
	$(BIN)/python -m pip install --upgrade pip

$(VENV)/.installed-run: $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install -e .
	touch $@

$(VENV)/.installed-test: $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install -e '.[test,bench,dds]'
	touch $@ $(VENV)/.installed-run

# `make run PORT=8010` (or HALLWAY_PORT=8010 make run) serves on another port.
run: $(VENV)/.installed-run
	$(BIN)/hallway serve $(if $(PORT),--port $(PORT))

test: $(VENV)/.installed-test
	$(BIN)/ruff check .
	$(BIN)/python -m pytest -n 2 --dist loadgroup

lint: $(VENV)/.installed-test
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

bench: $(VENV)/.installed-test
	$(BIN)/python bench/controller.py --quick

clean:
	rm -rf $(VENV)
