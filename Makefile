# uavfire: the front door. `make help` lists the targets.
# Every target installs what it needs on first use (a .venv in the checkout).

PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed-stamp
# The main job's sweep (conf/experiment/): paper = 3 cities x 4 planners x 20 seeds x 7 days
EXPERIMENT ?= paper
# each experiment has its own results directory (its conf/experiment/*.yaml `out`), never shared
OUT    ?= results/$(EXPERIMENT)
JOBS   ?= $(shell nproc)

# numba's on-disk cache stays inside the checkout (git-ignored)
export NUMBA_CACHE_DIR ?= $(CURDIR)/.numba_cache

.DEFAULT_GOAL := help
.PHONY: help install pyc install-ray lock test sweep weights contested bench bench-check bench-baseline bench-peers report check movingai clean

help: ## list the targets
	@grep -E '^[a-z-]+:.*## ' $(MAKEFILE_LIST) | awk -F':.*## ' '{printf "  make %-15s %s\n", $$1, $$2}'

# uv (locked itself) installs the locked versions; pip took minutes of every fresh checkout and of CI.
# --compile-bytecode as pip does: this environment sets PYTHONDONTWRITEBYTECODE, so without it every
# process would compile numpy, scipy, pandas ... from source on import (3x the import time)
UV     := $(VENV)/bin/uv
UVPIP  := $(UV) pip install --quiet --compile-bytecode --python $(PY) -c requirements.lock

# ... and uavfire's own bytecode, which an editable install leaves to the first import: with
# PYTHONDONTWRITEBYTECODE every process compiled the package again (0.2 s of the cold start to the
# first plan, docs/benchmarks.md). checked-hash: a file is used only while its source's hash matches,
# so an edited module compiles in memory as before, never runs stale (`make pyc` refreshes them all)
PYC    := $(PY) -m compileall -q --invalidation-mode checked-hash uavfire

install: $(STAMP) ## create .venv and install uavfire (editable) with its test and osm extras, at the locked versions
$(STAMP): pyproject.toml requirements.lock
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet -c requirements.lock uv
	$(UVPIP) -e '.[test,osm]'
	$(PYC)
	touch $(STAMP)

pyc: install ## compile uavfire's bytecode again (after edits; install does it once)
	$(PYC)

install-ray: install ## add the ray extra (hydra-ray-launcher and Ray, about 1 GB) at the locked versions
	$(UVPIP) -e '.[test,osm,ray]'

lock: ## re-resolve requirements.lock from pyproject.toml (keeps locked versions where they still fit)
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet -c requirements.lock uv
	$(VENV)/bin/uv pip compile pyproject.toml --extra test --extra osm --extra ray --universal --python-version 3.11 -q -o requirements.lock

test: install ## run the test suite, one pytest worker per core (pytest-xdist; tests with their own tmp dirs)
	$(PY) -m pytest -q -n $(JOBS) --dist worksteal

sweep: install ## the main job: the paper sweep (cities x planners x 20 seeds) into $(OUT)/, then the report
	$(PY) -m uavfire.bench --multirun experiment=$(EXPERIMENT) hydra/launcher=joblib \
		hydra.launcher.n_jobs=$(JOBS) out=$(OUT)
	$(PY) -m uavfire.report $(OUT)

weights: install ## eq. 16's time term: improved A* over b/a = 0..100 and exact A* -> results/weights/, its report
	$(PY) -m uavfire.bench --multirun experiment=weights_reference hydra/launcher=joblib hydra.launcher.n_jobs=$(JOBS)
	$(PY) -m uavfire.bench --multirun experiment=weights hydra/launcher=joblib hydra.launcher.n_jobs=$(JOBS)
	$(PY) -m uavfire.report results/weights

contested: install ## a contested airspace (shared pool, 4 UAVs per fire, overlapping missions), resolve vs sipp -> results/contested/, checked, report
	$(PY) -m uavfire.bench --multirun experiment=contested hydra/launcher=joblib hydra.launcher.n_jobs=$(JOBS)
	$(PY) -m uavfire.check results/contested
	$(PY) -m uavfire.report results/contested

bench: install ## speed benchmarks (pytest-benchmark), compile time reported apart
	$(PY) -m pytest benchmarks --benchmark-only --benchmark-columns=min,median,mean,rounds -q

bench-check: install ## the CI performance gate: the gate benchmarks against benchmarks/baseline.json
	$(PY) benchmarks/gate.py check

bench-baseline: install ## re-record benchmarks/baseline.json on purpose (docs/benchmarks.md says when)
	$(PY) benchmarks/gate.py baseline

# the peers extra (pathfinding3d, python-motion-planning, ompl; about 0.7 GB, mostly the VTK
# that python-motion-planning pulls in): only bench-peers installs it, constrained by the lock
# so the main dependencies stay as locked. PEERS_ARGS: options of benchmarks/peers/run.py
PEERS_STAMP := $(VENV)/.peers-stamp
PEERS_ARGS  ?=
$(PEERS_STAMP): $(STAMP) pyproject.toml
	$(UVPIP) -e '.[test,osm,peers]'
	touch $(PEERS_STAMP)

bench-peers: $(PEERS_STAMP) ## optional: exact A* and RRT* beside pathfinding3d, python-motion-planning and OMPL -> results/peers/peers.md
	$(PY) benchmarks/peers/run.py --out results/peers $(PEERS_ARGS)

movingai: install ## exact A* on every shipped MovingAI scenario
	$(PY) -m uavfire.movingai ../shared/data/movingai/arena.map ../shared/data/movingai/arena.map.scen
	$(PY) -m uavfire.movingai ../shared/data/movingai/Simple.3dmap ../shared/data/movingai/Simple.3dmap.3dscen

report: install ## tables and figures from $(OUT)/ into $(OUT)/report/
	$(PY) -m uavfire.report $(OUT)

check: install ## independent separation / obstacle check of every trajectory in $(OUT)/
	$(PY) -m uavfire.check $(OUT)

clean: ## remove caches (keeps .venv and results/)
	rm -rf .numba_cache .pytest_cache .benchmarks .hypothesis
	find . -name __pycache__ -not -path './.venv/*' -prune -exec rm -rf {} +
