# Quick start: `make demo` then `make test` (Python 3.11+).
# `make demo` installs only what stuntman needs to run (no test tools); `make test` adds the `test` extra.
PYTHON ?= python3.11
VENV   ?= .venv
PY      = $(VENV)/bin/python
DEMO_SCENARIO ?= fig1
export MUJOCO_GL ?= egl

# Stamp files: one per installed set, each redone when pyproject.toml changes; the test set builds on
# the demo set, so `make demo` then `make test` installs the base once and only adds the extras.
BASE_STAMP = $(VENV)/.installed-base
TEST_STAMP = $(VENV)/.installed-test

.PHONY: venv install install-test demo test bench clean-runs

$(BASE_STAMP): pyproject.toml
	@command -v $(PYTHON) >/dev/null 2>&1 || { echo "error: $(PYTHON) not found; set PYTHON=/path/to/python3.11+"; exit 2; }
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e .
	@touch $@

$(TEST_STAMP): $(BASE_STAMP) pyproject.toml
	$(PY) -m pip install -q -e ".[test]"
	@touch $@

venv install: $(BASE_STAMP)

install-test: $(TEST_STAMP)

# Runs the paper's Fig. 1 with a video, writes the replay page, then lists what was written.
demo: $(BASE_STAMP)
	@start=$$(date +%s); out=runs/demo-$$(date +%Y%m%d-%H%M%S); \
	$(VENV)/bin/stuntman run $(DEMO_SCENARIO) --video --out $$out && \
	$(VENV)/bin/stuntman view $$out >/dev/null && \
	echo "demo finished in $$(( $$(date +%s) - start )) s; outputs in $$out/: $$(cd $$out && ls -p | tr '\n' ' ')" && \
	echo "watch $$out/video.mp4, or open $$out/replay.html in a browser (3D, offline)"

test: $(TEST_STAMP)
	$(PY) -m pytest -q

bench: $(BASE_STAMP)
	$(PY) benchmarks/bench_stand.py
