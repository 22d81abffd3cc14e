PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: install demo test lint tutorial bench clean

install: $(STAMP)

$(STAMP): pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[test]'
	touch $(STAMP)

demo: install
	$(BIN)/kinecal demo --out demo-output

test: install
	MPLBACKEND=Agg $(BIN)/python -m pytest

lint: install
	$(BIN)/mypy
	$(BIN)/ruff check src

tutorial: install
	bash examples/tutorial.sh tutorial-output

bench: install
	$(BIN)/pip install --quiet -e '.[bench]'

clean:
	rm -rf $(VENV) demo-output tutorial-output build src/*.egg-info .mypy_cache .ruff_cache
