# coldspray-smd: the two commands a new user needs. Each creates .venv and installs what it needs.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: demo test test-fast lint clean

# pip install builds the C++ plugin too; reinstall when its sources change
$(STAMP): pyproject.toml plugin/CMakeLists.txt $(wildcard plugin/src/*)
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/coldspray run seed-2d --out results/seed-2d
	$(BIN)/coldspray analyse results/seed-2d
	$(BIN)/coldspray report results/seed-2d
	@$(BIN)/python tools/demo_summary.py results/seed-2d

# everything: lint, then every test (LAMMPS, plugin, MPI and slow ones too); the CI command.
# -n auto: one pytest-xdist worker per core the process may use (2 here, more on a bigger CI
# machine; PYTEST_XDIST_AUTO_NUM_WORKERS=N overrides); worksteal: an idle worker takes queued tests
# from the other (tests/conftest.py puts the `slow` ones first); --durations=25 lists the slowest.
test: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/python -m pytest -q -n auto --dist worksteal --durations=25

# no LAMMPS run, no plugin build, no MPI: under a minute
test-fast: $(STAMP)
	$(BIN)/python -m pytest -q -m "not lammps and not plugin and not mpi and not slow"

lint: $(STAMP)
	$(BIN)/ruff check .

clean:
	rm -rf $(VENV) results build *.egg-info
