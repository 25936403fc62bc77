# The two set-up commands of the README: `make run` and `make test`.
# Both create .venv with the machine's python3 and install cutpipe into it.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
STORE  ?= out/store

.PHONY: run test lint typecheck bench schemas clean lock

$(STAMP): pyproject.toml constraints.txt
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -c constraints.txt -e '.[dev]'
	touch $(STAMP)

run: $(STAMP)
	$(BIN)/cutpipe run --out $(STORE)

test: $(STAMP)
	OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 $(BIN)/python -m pytest -q -n 2

lint: $(STAMP)
	$(BIN)/ruff check cutpipe tests bench
	$(BIN)/ruff format --check cutpipe tests bench
	$(BIN)/mypy cutpipe

schemas: $(STAMP)
	$(BIN)/python -c 'from cutpipe.core.schemas import main; main()' --write schemas

bench: $(STAMP)
	$(BIN)/python bench/run_all.py

# pin the libraries of a .venv whose `make test` passed (then commit constraints.txt)
lock: $(STAMP)
	{ sed -n '1,3p' constraints.txt; $(BIN)/python -m pip freeze --exclude-editable | grep -v '^cutpipe'; } > constraints.txt.new
	mv constraints.txt.new constraints.txt

clean:
	rm -rf out
