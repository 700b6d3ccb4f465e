# Two commands do all the set-up on a fresh machine with Python 3.11+:
#   make report   the main job on the bundled paper model -> out/report/
#   make test     the default (fast) test suite
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: report test test-all bench clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[all]"
	touch $(STAMP)

report: $(STAMP)
	$(BIN)/flexchaos report --preset quick --out out/report

# two workers, one per core (pytest-xdist; a test file stays on one worker, so its module fixtures
# are built once): 6 min 16 s against 13 min 41 s in one process on this machine
test: $(STAMP)
	$(BIN)/python -m pytest -n 2 --dist loadfile

test-all: $(STAMP)
	$(BIN)/python -m pytest -n 2 --dist loadfile -m ""

bench: $(STAMP)
	$(BIN)/python benchmarks/run_all.py

clean:
	rm -rf out build *.egg-info .pytest_cache
