# Two commands do all the set-up: `make demo` and `make test`.
# Each bootstraps .venv/ on first use (and libLLVM >= 16 for Dr.Jit) and reuses it after.
SHELL := /bin/bash
VENV  ?= .venv
PY    := $(VENV)/bin/python
STAMP := $(VENV)/.mitsuba-ir-installed

.PHONY: demo test setup clean

setup: $(STAMP)

$(STAMP): pyproject.toml scripts/setup.sh
	@scripts/setup.sh "$(VENV)"
	@touch "$@"

demo: $(STAMP)
	$(VENV)/bin/mitsuba-ir demo

test: $(STAMP)
	$(PY) -m pytest -q

clean:
	rm -rf "$(VENV)" build *.egg-info .pytest_cache .hypothesis
