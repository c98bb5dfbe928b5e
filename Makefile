# Two entry points (see README): `make demo` and `make test`. Both create .venv on first use.
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.stamp-install
OUT    ?= results

.PHONY: demo test test-long lint bench clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[dev,fast,peers,mujoco,sweep]"
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/fr5-admittance demo --out $(OUT)

lint: $(STAMP)
	$(BIN)/ruff check src tests examples benchmarks
	$(BIN)/ruff format --check src tests examples benchmarks

# Every core runs tests (pytest-xdist); the tests sharing cached scenario runs stay on one.
test: lint
	$(BIN)/python -m pytest -n auto --dist loadgroup

# The tests too long for every run (README tables over the paper's 0.1 ms scenarios, ...).
test-long: $(STAMP)
	$(BIN)/python -m pytest -n auto --dist loadgroup -m long

bench: $(STAMP)
	$(BIN)/fr5-admittance bench ik
	$(BIN)/fr5-admittance bench loop
	$(BIN)/fr5-admittance bench mujoco

clean:
	rm -rf $(VENV) results .pytest_cache .ruff_cache .hypothesis
