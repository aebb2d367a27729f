# The two commands a newcomer needs: `make demo` and `make test`.
# Each creates .venv when it is missing and installs the project into it first.
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.plclab-installed
# the project file `make demo` runs, e.g. make demo PROJECT=ladder_programs/silva2013_ladder.toml
PROJECT ?= ladder_programs/silva2013.toml

.PHONY: demo test lint bench clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev,design,browser,opcua,mqtt]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/plclab demo --project $(PROJECT)

# mypy checks the packages listed in pyproject.toml's [tool.mypy] files.
lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/mypy

# The system programs the tests run (chromium) come first: tools/system-packages.sh installs them or
# says how; tools/fuxa.sh and tools/node-red.sh install FUXA and Node-RED (npm) into ~/.cache/plclab
# once. tools/pytest.sh runs the suite in parallel, then the real-time tests alone.
test: lint
	@bash tools/system-packages.sh
	@bash tools/fuxa.sh >/dev/null
	@bash tools/node-red.sh >/dev/null
	@bash tools/pytest.sh $(BIN)/python

bench: $(STAMP)
	for f in benchmarks/bench_*.py; do echo "== $$f"; $(BIN)/python $$f || exit 1; done

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache .benchmarks test-output
