# The README's two commands: `make demo` and `make test`. Both install into .venv/ first if needed.
# `make demo`: Cassie walks (stand, step in place, then sP1-cP2 to 0.2 m/s at t = 3.5 s) and writes
# out/demo/cassie_walk.{json,png,mp4,npz}. `make figures`: every figure of the paper into out/figures/.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
SHARED_MENAGERIE := $(abspath ../shared/menagerie)
# Use the shared copy of the Cassie model when it is there (CI, development machines); elsewhere
# mujoco-menagerie downloads the model on first use.
ifneq ($(wildcard $(SHARED_MENAGERIE)/agility_cassie),)
export MENAGERIE_ROOT ?= $(SHARED_MENAGERIE)
endif
export MPLBACKEND := Agg
export MUJOCO_GL ?= egl

.PHONY: install demo figures test test-fast test-min lint typecheck format bench clean

$(STAMP): pyproject.toml
	@echo "make install: creating $(VENV)/ and installing hlip with its dependencies (about 1 min)"
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --progress-bar off -e '.[dev]'
	@echo "make install: compiling the controller's numba kernels ahead of time (about a minute of CPU, cached in __pycache__)"
	$(BIN)/python -c "from hlip.robots.cassie import load_model; from hlip.sim.loop import warm_up; warm_up(load_model())"
	touch $(STAMP)

install: $(STAMP)

demo: $(STAMP)
	mkdir -p out/demo
	$(BIN)/hlip cassie walk --sagittal p1 --coronal p2 --velocity 0.2 0 --log out/demo/cassie_walk \
		--plot out/demo/cassie_walk.png --video out/demo/cassie_walk.mp4 --json > out/demo/cassie_walk_summary.json
	@echo "wrote out/demo/: cassie_walk_summary.json, cassie_walk.png, cassie_walk.mp4, cassie_walk.npz/.json"

figures: $(STAMP)
	$(BIN)/hlip figures --out out/figures

test: $(STAMP)
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/ruff format --check src tests benchmarks
	$(BIN)/mypy
	$(BIN)/lint-imports --no-cache
	$(BIN)/python -m pytest -n 2 --durations=15

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/ruff format --check src tests benchmarks
	$(BIN)/lint-imports --no-cache

typecheck: $(STAMP)
	$(BIN)/mypy

format: $(STAMP)
	$(BIN)/ruff format src tests benchmarks
	$(BIN)/ruff check --fix src tests benchmarks

test-fast: $(STAMP)
	$(BIN)/python -m pytest -n 2 -m "not slow"

# The fast tests at the lowest versions pyproject.toml allows for its direct dependencies (uv's
# lowest-direct resolution), in a separate venv with its own numba cache.
MIN_VENV := .venv-min
test-min:
	test -x $(MIN_VENV)/bin/python || $(PYTHON) -m venv $(MIN_VENV)
	$(MIN_VENV)/bin/python -m pip install --quiet --upgrade uv
	$(MIN_VENV)/bin/uv pip install --python $(MIN_VENV)/bin/python --resolution lowest-direct --reinstall-package hlip -e '.[dev]'
	$(MIN_VENV)/bin/python -m pip list 2>/dev/null | grep -i -E '^(numpy|scipy|matplotlib|casadi|mujoco|mujoco-menagerie|proxsuite|daqp|numba|pillow|imageio|imageio-ffmpeg) '
	NUMBA_CACHE_DIR=$(abspath $(MIN_VENV))/numba-cache $(MIN_VENV)/bin/python -m pytest -n 2 -m "not slow" -p no:cacheprovider

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_hlip.py
	$(BIN)/python benchmarks/bench_aslip.py
	$(BIN)/python benchmarks/bench_cassie.py

clean:
	rm -rf $(VENV) $(MIN_VENV) out
