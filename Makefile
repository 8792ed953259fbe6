# The README's two commands: `make demo` (the main job) and `make test`. Both set up everything.
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
SEED ?= 0

.PHONY: help setup demo test lint format bench clean

help:
	@echo "make demo   set up, then tune the hallway at quick scale (plots + test video in runs/demo, media/)"
	@echo "make test   set up, then lint and run the test suite"
	@echo "make lint   ruff check, format check and mypy over altruism_mj/ and training/"
	@echo "make bench  measure training throughput"

$(STAMP): pyproject.toml scripts/setup_system.sh
	bash scripts/setup_system.sh
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e '.[dev,ray]'
	touch $(STAMP)

setup: $(STAMP)

demo: setup
	rm -rf runs/demo media/hallway/test_*
	$(BIN)/altruism-mj tune hallway --config quick --seed $(SEED) --out runs/demo --media media
	$(BIN)/altruism-mj report runs/demo
	cp runs/demo/best/*.png media/hallway/  # every figure the report links, next to it
	sed "s#(best/#(#g" runs/demo/report.md > media/hallway/report.md  # the media copy is flat

test: setup lint
	$(BIN)/python -m pytest -q

lint: setup
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/mypy

format: setup
	$(BIN)/ruff format .
	$(BIN)/ruff check --fix .

bench: setup
	$(BIN)/altruism-mj bench --json runs/bench.json

clean:
	rm -rf runs build dist *.egg-info
