# Everything a newcomer needs, from a machine with only Python 3.11 and pip:
#   make demo   set up .venv, then run the main job on the built-in default
#   make test   set up .venv, then run the whole suite
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed-stamp

.PHONY: demo test test-slow lint bench figures replay-logs clean

$(STAMP): pyproject.toml
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	@# orangebox 0.5.0 (the betaflight extra) declares console scripts without a callable: pip
	@# installs the package, then exits 1 on them. Installed first and checked by importing
	@# it, the extra is already satisfied on the line after.
	$(PY) -m pip install --quiet 'orangebox>=0.5,<0.6' 2>/dev/null || $(PY) -c 'import orangebox'
	$(PY) -m pip install --quiet -e '.[test,dev,betaflight]'
	$(PY) -m pip install --quiet --no-deps 'MAVProxy==1.8.75'
	@touch $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/uav-energy demo

test: $(STAMP)
	$(PY) -m pytest -q -m "not slow"

test-slow: $(STAMP)
	$(PY) -m pytest -q -m slow

lint: $(STAMP)
	$(VENV)/bin/ruff check src tests tools
	$(VENV)/bin/mypy

bench: $(STAMP)
	$(PY) tools/bench_model.py
	$(PY) tools/bench_pipeline.py

replay-logs: $(STAMP)
	$(PY) tools/make_replay_logs.py

figures: $(STAMP)
	$(VENV)/bin/uav-energy paper --figures docs/figures

clean:
	rm -rf $(VENV) build *.egg-info src/*.egg-info .pytest_cache .hypothesis
