# Everything a user needs: `make demo` and `make test` each work on a fresh clone.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: install demo test lint bench results-small results-loop results-rooms-choice \
	results-office-collision clean

$(STAMP): pyproject.toml constraints.txt
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -c constraints.txt -e '.[dev]'
	touch $(STAMP)

install: $(STAMP)

demo: $(STAMP)
	$(BIN)/lirl demo --stochastic --out runs/demo
	$(BIN)/lirl demo --scenario room --stochastic --out runs/demo-room

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/ruff format --check src tests benchmarks
	$(BIN)/mypy
	$(BIN)/lint-imports

test: lint
	$(BIN)/pytest -n 2 tests

bench: $(STAMP)
	$(BIN)/lirl bench env --scenario office --steps 20000
	$(BIN)/lirl bench env --scenario warehouse --steps 20000
	$(BIN)/lirl bench env --scenario outdoor --steps 20000

# The paper's experiments at the small scale (resumable: run it again after a kill), copied
# into results/small/ with their report (docs/benchmarks.md). The trials already committed
# there are copied in first, so a new machine continues the suite instead of redoing them.
results-small: $(STAMP)
	mkdir -p runs/exp/small/trials
	for trial in results/small/trials/*/; do \
		[ -d "$$trial" ] || continue; \
		here="runs/exp/small/trials/$$(basename "$$trial")"; \
		[ -f "$$here/result.json" ] || { rm -rf "$$here" && cp -R "$$trial" "$$here"; } || exit 1; \
	done
	[ -f runs/exp/small/experiment.json ] || cp results/small/experiment.json runs/exp/small/
	$(BIN)/lirl experiment run all --scale small --out runs/exp/small --cpus-per-trial 1
	$(BIN)/python benchmarks/export_experiment.py runs/exp/small results/small
	$(BIN)/lirl experiment report results/small --html

# Issue 20 §1: coverage per hour of the three training-loop settings, 3 seeds × 1 hour each,
# two runs at a time (JOBS=1: one), so 4.5 hours or more on 2 cores; resumable, and the runs
# another machine finished (kept in results/loop/runs) are not trained again; written to
# results/loop/.
results-loop: $(STAMP)
	PATH="$(CURDIR)/$(BIN):$$PATH" benchmarks/loop_per_hour_all.sh runs/loop 3600 results/loop

# Issue 20 §2, choosing the rooms fine-tune's checkpoint on a validation split: 3 seeds,
# scored on the twelve held-out maps (resumable).
results-rooms-choice: $(STAMP)
	PATH="$(CURDIR)/$(BIN):$$PATH" benchmarks/rooms_checkpoint_choice_all.sh runs/rooms-choice \
		350000 results/rooms-choice

# Issue 20 §3: the office fine-tune under four collision terms, 3 seeds each (resumable).
results-office-collision: $(STAMP)
	PATH="$(CURDIR)/$(BIN):$$PATH" benchmarks/office_collision_all.sh runs/office-collision \
		350000 results/office-collision

clean:
	rm -rf $(VENV) runs .pytest_cache .mypy_cache .ruff_cache
