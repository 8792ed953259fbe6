# The README's two commands: `make demo` (the main job) and `make test`. Both set up everything.
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
SEED ?= 0

.PHONY: help setup demo gallery test lint format bench sb3-example clean reproduce

help:
	@echo "make demo   set up, then tune the hallway at quick scale (plots + test video in runs/demo, media/)"
	@echo "make test   set up, then lint and run the test suite"
	@echo "make lint   ruff check, format check and mypy over altruism_mj/, training/ and examples/"
	@echo "make bench  measure training throughput"
	@echo "make gallery  train each game at quick scale, render the README's GIFs into media/gallery/"
	@echo "make sb3-example  PPO (Stable-Baselines3) on the hallway via SuperSuit and the vector API"
	@echo "make reproduce GAME=hallway [SCALE=medium] [REPRO=runs/reproduce-GAME]"
	@echo "            run (or resume) the study's experiments, then publish docs/reproduction/GAME.md"

$(STAMP): pyproject.toml scripts/setup_system.sh
	bash scripts/setup_system.sh
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e '.[dev,ray]'
	touch $(STAMP)

setup: $(STAMP)

# demo: after the GA, the best member's test game (the one best/ showed, in done.json) at
# 1280x720 with its HUD, and the same game beside its selfish counterfactual, in one pass
demo: setup
	rm -rf runs/demo media/hallway/test_*
	$(BIN)/altruism-mj tune hallway --config quick --seed $(SEED) --out runs/demo --media media
	K=$$($(BIN)/python -c "import json; print(json.load(open('runs/demo/best/done.json'))['test'])"); \
	$(BIN)/altruism-mj render runs/demo/best --test $$K --compare selfish --also-learned
	$(BIN)/altruism-mj report runs/demo
	cp runs/demo/best/*.png runs/demo/best/*.mp4 media/hallway/  # every figure and video the report links
	sed "s#(best/#(#g" runs/demo/report.md > media/hallway/report.md  # the media copy is flat

test: setup lint
	$(BIN)/python -m pytest -q -n auto --dist loadfile --durations=15  # a worker per core; a file's fixtures stay on one

lint: setup
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/mypy

format: setup
	$(BIN)/ruff format .
	$(BIN)/ruff check --fix .

GAME ?= hallway
SCALE ?= medium
REPRO ?= runs/reproduce-$(GAME)
reproduce: setup
	if [ -f $(REPRO)/reproduce.json ]; then $(BIN)/altruism-mj reproduce $(GAME) --resume $(REPRO); \
	else $(BIN)/altruism-mj reproduce $(GAME) --scale $(SCALE) --out $(REPRO); fi
	rm -rf docs/reproduction/$(GAME) && mkdir -p docs/reproduction/$(GAME)
	cp $(REPRO)/figures/*.png $(REPRO)/figures/*.mp4 $(REPRO)/reproduction.json $(REPRO)/reproduce.json $(REPRO)/stages.json docs/reproduction/$(GAME)/
	sed "s#(figures/#($(GAME)/#g" $(REPRO)/reproduction.md > docs/reproduction/$(GAME).md

# The README gallery: each game trained at quick scale (seed 0), its default test game (a passed
# one with an altruist where there is one) as a short GIF, by the project's own commands.
# Fixed cameras keep the GIFs small (GIF compresses what does not move); long games are sped up.
GALLERY := runs/gallery
gallery: setup
	mkdir -p media/gallery
	for game in hallway stag_hunt room; do \
	  rm -rf $(GALLERY)/$$game; \
	  $(BIN)/altruism-mj train $$game --config quick --seed $(SEED) --out $(GALLERY)/$$game || exit 1; \
	done
	$(BIN)/altruism-mj render $(GALLERY)/hallway --size 640x360 --fps 24 --speed 2 --camera frame \
	  --out $(GALLERY)/hallway/gallery.mp4 --gif media/gallery/hallway.gif
	$(BIN)/altruism-mj render $(GALLERY)/stag_hunt --size 640x360 --fps 24 --camera frame \
	  --out $(GALLERY)/stag_hunt/gallery.mp4 --gif media/gallery/stag_hunt.gif
	$(BIN)/altruism-mj render $(GALLERY)/room --size 640x360 --fps 24 --speed 4 --camera angled \
	  --out $(GALLERY)/room/gallery.mp4 --gif media/gallery/room.gif

# --paired 5: training / limit also from adjacent windows, steadier on a shared host (five
# rounds of a 2.5 s limit window and a ~5 s training at the default 10 s: ~40 s more a game)
bench: setup
	$(BIN)/altruism-mj bench --paired 5 --json runs/bench.json

# torch==2.13.0 first: that pin takes the CPU build kept on this machine's disk, where a plain
# 'torch' (asked for by stable-baselines3) would download a CUDA build of several GB
sb3-example: setup
	$(BIN)/python -m pip install -q torch==2.13.0
	$(BIN)/python -m pip install -q -e '.[dev,ray,sb3]'
	$(BIN)/python -m examples.sb3_ppo --env hallway --path supersuit --out runs/sb3_ppo/supersuit.json
	$(BIN)/python -m examples.sb3_ppo --env hallway --path vector --out runs/sb3_ppo/vector.json

clean:
	rm -rf runs build dist *.egg-info
