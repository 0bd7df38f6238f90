# The README's two commands: `make repro` (set up + run the pipeline) and `make test`.
# The venv gets the dev tools and the optional gym + sb3 extras (the Gymnasium adapter, SB3 PPO), so
# the tests run them; the package itself needs neither (`pip install -e .`).
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
EXTRAS := .[dev,gym,sb3]
# The lock: the exact version of every package `make setup` installs (docs/pipeline.md, "Installs").
LOCK := constraints.txt
# The UCY files: $SOCIALNAV_DATA_MIRROR if set, else the folder shared/data/ucy beside the clone when it exists (the CI layout),
# else `socialnav fetch` downloads the pinned public copies.
SOCIALNAV_DATA_MIRROR ?= $(if $(wildcard ../shared/data/ucy/students003.vsp),$(abspath ../shared/data/ucy))
export SOCIALNAV_DATA_MIRROR

.PHONY: setup lock repro benchmark replicate test test-ray lint bench screenshot clean

$(STAMP): pyproject.toml $(LOCK)
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -c $(LOCK) -e '$(EXTRAS)'
	$(BIN)/python -m socialnav.env.warm
	touch $(STAMP)

setup: $(STAMP)

# Re-resolve the lock: install into a throwaway venv without it (the newest versions pyproject.toml
# allows), then record what got installed. torch loses its local label (2.13.0+cpu -> 2.13.0), so
# the pin matches the CPU wheel and the plain PyPI build alike. `make setup` then follows the new lock.
LOCK_VENV := .venv-lock
lock:
	rm -rf $(LOCK_VENV)
	$(PY) -m venv $(LOCK_VENV)
	$(LOCK_VENV)/bin/python -m pip install -q --upgrade pip
	$(LOCK_VENV)/bin/python -m pip install -q -e '$(EXTRAS)'
	{ echo "# Written by make lock: every package that make setup installs (pip install -e '$(EXTRAS)'), pinned."; \
	  $(LOCK_VENV)/bin/python -m pip freeze --exclude-editable | sed -E 's/^([Tt]orch==[^+]+)\+.*/\1/'; } > $(LOCK).tmp
	mv $(LOCK).tmp $(LOCK)
	rm -rf $(LOCK_VENV)

# Every stale stage of the main run (the report and what it depends on) in dependency order on every core; each is recorded in dvc.lock as it
# finishes (socialnav repro: DVC's stages and rules, run in parallel), then README's results table from the
# report (socialnav readme). A second `make repro` does nothing.
# `make repro PROFILE=profiles/paper.yaml` first writes the profile's values into params.yaml (socialnav profile).
repro: setup
	$(if $(PROFILE),PATH=$(CURDIR)/$(BIN):$$PATH $(BIN)/socialnav profile $(PROFILE))
	PATH=$(CURDIR)/$(BIN):$$PATH $(BIN)/socialnav repro report
	PATH=$(CURDIR)/$(BIN):$$PATH $(BIN)/socialnav readme

# The ETH/UCY leave-one-out benchmark (docs/benchmark.md): the bench_* stages of dvc.yaml, every fold of
# benchmark.folds, to reports/benchmark.md; then README's benchmark table. Shares data/scenes and data/features
# with `make repro`; neither runs the other's training. `make benchmark PROFILE=...` as for repro.
benchmark: setup
	$(if $(PROFILE),PATH=$(CURDIR)/$(BIN):$$PATH $(BIN)/socialnav profile $(PROFILE))
	PATH=$(CURDIR)/$(BIN):$$PATH $(BIN)/socialnav repro bench_report
	PATH=$(CURDIR)/$(BIN):$$PATH $(BIN)/socialnav readme --benchmark

# Replication, measured (after `make benchmark`): the benchmark again on new seeds and on the native float path, each
# in its clone under replicas/, then reports/replication.md: does each rerun's mean fall inside the first run's
# prediction interval (docs/benchmark.md#replication)? Costs two more benchmarks; a second call resumes.
replicate: setup
	PATH=$(CURDIR)/$(BIN):$$PATH $(BIN)/socialnav replicate

# The guards first (seconds): ruff over the code and the tests, mypy over every file of socialnav/ and pipeline/
# ([tool.mypy] in pyproject.toml, with pydantic's plugin). Then two workers (the CI machine has
# 2 cores), each test file on one of them: module fixtures are built once.
TEST_WORKERS ?= 2
test: setup
	$(BIN)/ruff check socialnav pipeline tests
	$(BIN)/python -m mypy
	PATH=$(CURDIR)/$(BIN):$$PATH $(BIN)/python -m pytest -q -n $(TEST_WORKERS) --dist loadfile --no-loadscope-reorder

# The multi-node test: a 2-node Ray cluster on 127.0.0.1, inside a network namespace (Ray binds to
# the machine's interface otherwise). Installs the ray extra first (needs the package index).
test-ray: setup
	$(BIN)/python -m pip install -q -c $(LOCK) -e '.[dev,gym,sb3,ray]'
	unshare -n sh -c 'ip link set lo up && PATH=$(CURDIR)/$(BIN):$$PATH RAY_AUTH_MODE=disabled $(BIN)/python -m pytest -q tests/pipeline/test_train_ray.py'

lint: setup
	$(BIN)/ruff check socialnav pipeline tests
	$(BIN)/python -m mypy

bench: setup
	$(BIN)/socialnav bench

# The figure of docs/recordings.md: orca and social_force overlaid on students001 pedestrian 12 (after `make repro`;
# a headless viewer: needs a Vulkan driver, on Debian `apt-get install mesa-vulkan-drivers`).
screenshot: setup
	$(BIN)/socialnav view --dataset students001 --ped 12 --method orca --method social_force \
		--screenshot docs/overlay_students001_ped12.png --frame 95

clean:
	rm -rf $(VENV) $(LOCK_VENV)
