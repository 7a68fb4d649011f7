# Quick start: `make demo` then `make test` (Python 3.11+).
PYTHON ?= python3.11
VENV   ?= .venv
PY      = $(VENV)/bin/python
export MUJOCO_GL ?= egl

.PHONY: venv install demo test bench clean-runs

$(VENV)/.installed: pyproject.toml
	@command -v $(PYTHON) >/dev/null 2>&1 || { echo "error: $(PYTHON) not found; set PYTHON=/path/to/python3.11+"; exit 2; }
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e ".[test]"
	@touch $@

venv install: $(VENV)/.installed

demo: $(VENV)/.installed
	$(VENV)/bin/stuntman run fig1 --video --out runs/demo-$$(date +%Y%m%d-%H%M%S)
	@echo "outputs: the run directory printed above (events.jsonl, summary.json, trajectory.npz, model.xml, timeline.png, video.mp4)"

test: $(VENV)/.installed
	$(PY) -m pytest -q

bench: $(VENV)/.installed
	$(PY) benchmarks/bench_stand.py
