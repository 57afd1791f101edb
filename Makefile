# fem_mooring — set-up, demo, tests.  See CONTRIBUTING.md for the layout.
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.setup-stamp
OUT    ?= results

.PHONY: setup peers demo demos test verify lint format bench trade cfd clean compat compat-debian13 compat-sid

setup: $(STAMP)

$(STAMP): pyproject.toml scripts/setup.sh
	bash scripts/setup.sh
	@touch $@

# Optional peers for side-by-side comparisons (MoorDyn v2, MoorPy); never the solver.
peers: setup
	$(PY) -m pip install -q --disable-pip-version-check -c $(VENV)/constraints.txt -e ".[peers]"

# The seed leg in the cheapest configuration of the work-precision study that meets 0.5 %
# on every quantity (docs/performance.md): P = 4 on 2 + 4 elements, Rosenbrock-W ra34pw2,
# adaptive (tolerance 1.5e-3, steps up to 0.1 s on a ladder of ratio 2 from 10 ms) with a
# kept Jacobian (kept through the slack-taut crossings), the outputs from its interpolant.
# DEMO_SETS= runs the scene as written
# (the paper's mesh, SSP-RK3 at CFL 0.5).
DEMO_SETS ?= --set lines.line1.elements=2 --set lines.line2.elements=4 \
	--set time.ts_type=rosw --set "time.petsc.ts_rosw_type='ra34pw2'" --set time.dt=0.01 \
	--set time.jacobian_lag=20 --set time.slack_refresh=false \
	--set "time.petsc.ts_adapt_type='basic'" \
	--set time.petsc.ts_rtol=0.0015 --set time.petsc.ts_atol=0.0015 \
	--set time.petsc.ts_adapt_dt_max=0.1 --set time.step_ratio=2 \
	--set "time.outputs='interpolate'"
demo: setup
	$(PY) -m fem_mooring run cases/leg_D0_cyclic.toml --out $(OUT)/demo $(DEMO_SETS)

# The literate demos (demos/) at full size, rendered to docs/demos/*.md with their figures.
demos: setup
	$(PY) scripts/render_demos.py --out docs/demos

test: peers
	$(PY) -m pytest -m "not slow" tests

verify: setup
	$(PY) -m pytest -m slow tests
	$(PY) -m fem_mooring verify mms --temporal --json $(OUT)/mms.json
	$(PY) -m fem_mooring verify extremes --json $(OUT)/extremes.json --markdown $(OUT)/extremes.md
	$(PY) verification/fig11_drag.py --out $(OUT)/fig11_drag.png
	$(PY) -m verification.identify_study --json $(OUT)/identify_study.json

bench: setup
	$(PY) -m fem_mooring bench cable --json $(OUT)/bench_cable.json

# Work-precision against MoorDyn (installs the peers first); about an hour on 2 cores.
trade: peers
	$(PY) -m fem_mooring bench trade --json $(OUT)/bench_trade.json

lint: setup
	$(VENV)/bin/ruff check fem_mooring buoy verification tests demos scripts
	$(VENV)/bin/ruff format --check fem_mooring buoy verification tests demos scripts

format: setup
	$(VENV)/bin/ruff format fem_mooring buoy verification tests demos scripts

# `make test` and `make demo` of the current commit in a Debian chroot (root, debootstrap),
# beside the same run on this machine: SUITE=trixie (Debian 13) or sid.  See CONTRIBUTING.md.
SUITE ?= trixie
compat:
	bash scripts/compat.sh $(SUITE)

compat-debian13:
	bash scripts/compat.sh trixie

compat-sid:
	bash scripts/compat.sh sid

# The prescribed-motion RANS reference (docs/cfd.md): Debian's OpenFOAM through apt when
# missing (root), the D0 leg at T_p = 5 s, then its last 3 periods imposed in OpenFOAM on
# the coarse mesh M1 (max Courant number 2: the motion-sized layers are thin; docs/cfd.md).
# Resumable: run it again after an interruption.
CFD_LEG := $(OUT)/cfd/leg_D0_T5
cfd: setup
	@if ! command -v pimpleFoam >/dev/null 2>&1 || [ ! -d /usr/share/openfoam/etc ]; then \
	  if [ "$$(id -u)" != 0 ]; then echo "make cfd: OpenFOAM is missing; as root: apt-get install -y openfoam"; exit 2; fi; \
	  echo "installing OpenFOAM (apt-get install -y openfoam)"; \
	  apt-get update -q && DEBIAN_FRONTEND=noninteractive apt-get install -y -q openfoam; fi
	@$(PY) -c "import json,sys; sys.exit(0 if json.load(open('$(CFD_LEG)/summary.json')).get('complete') else 1)" 2>/dev/null \
	  || $(PY) -m fem_mooring run cases/leg_D0_cyclic.toml --out $(CFD_LEG)
	$(PY) -m fem_mooring cfd run $(CFD_LEG) --period 5 --cycles 3 --buoy D0 --mesh M1 --set max_co=2 --out $(OUT)/cfd/D0_T5_M1

clean:
	rm -rf $(VENV) $(OUT) .pytest_cache
