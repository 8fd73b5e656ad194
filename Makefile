# Set-up and everyday commands. Needs only Python 3.10+ and make.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
OUT ?= results

.PHONY: demo test lint install bench reproduce clean

$(BIN)/python:
	$(PYTHON) -c 'import sys; sys.exit(0 if sys.version_info >= (3, 10) else "forcecontrol needs Python 3.10 or newer")'
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(VENV)/.installed: $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $@

install: $(VENV)/.installed

demo: install
	MPLBACKEND=Agg $(BIN)/forcecontrol run demo-impedance-panda --out $(OUT)

# two test workers, one BLAS/OpenMP thread each, as reproduce's workers (src/forcecontrol/_workers.py)
test: install lint
	MPLBACKEND=Agg OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 $(BIN)/python -m pytest -q -n 2 --durations=15

lint: install
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/mypy

reproduce: install
	MPLBACKEND=Agg $(BIN)/forcecontrol reproduce --out $(OUT)

bench: install
	for f in benchmarks/bench_*.py; do echo "== $$f"; $(BIN)/python $$f || exit 1; done

clean:
	rm -rf $(VENV) build src/*.egg-info .pytest_cache
