# fem_mooring — set-up, demo, tests.  See CONTRIBUTING.md for the layout.
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.setup-stamp
OUT    ?= results

.PHONY: setup demo test verify lint format bench clean

setup: $(STAMP)

$(STAMP): pyproject.toml scripts/setup.sh
	bash scripts/setup.sh
	@touch $@

demo: setup
	$(PY) -m fem_mooring run cases/leg_D0_cyclic.toml --out $(OUT)/demo

test: setup
	$(PY) -m pytest -m "not slow" tests

verify: setup
	$(PY) -m pytest -m slow tests
	$(PY) -m fem_mooring verify mms --temporal --json $(OUT)/mms.json
	$(PY) -m fem_mooring verify extremes --json $(OUT)/extremes.json --markdown $(OUT)/extremes.md
	$(PY) verification/fig11_drag.py --out $(OUT)/fig11_drag.png

bench: setup
	$(PY) -m fem_mooring bench cable --json $(OUT)/bench_cable.json

lint: setup
	$(VENV)/bin/ruff check fem_mooring buoy verification tests
	$(VENV)/bin/ruff format --check fem_mooring buoy verification tests

format: setup
	$(VENV)/bin/ruff format fem_mooring buoy verification tests

clean:
	rm -rf $(VENV) $(OUT) .pytest_cache
