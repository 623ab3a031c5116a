# Two commands: `make demo` and `make test`. Each creates .venv when it is missing, and right after
# installing compiles the numba kernels once (`hexaband warm`, with a progress bar), so that the first
# demo runs on a warm cache; `make warm` does it again (after editing a kernel, say).
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test bench warm clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	$(BIN)/hexaband warm
	touch $(STAMP)

warm: $(STAMP)
	$(BIN)/hexaband warm

demo: $(STAMP)
	$(BIN)/hexaband demo

test: $(STAMP)
	$(BIN)/python -m pytest

bench: $(STAMP)
	for b in benchmarks/*.py; do [ "$$(basename $$b)" = common.py ] || $(BIN)/python $$b || exit 1; done

clean:
	rm -rf $(VENV) build src/*.egg-info
