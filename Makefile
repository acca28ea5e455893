# Two commands do all the set-up: `make demo` and `make test`.
# Each bootstraps .venv/ on first use (and libLLVM >= 16 for Dr.Jit) and reuses it after.
SHELL := /bin/bash
VENV  ?= .venv
PY    := $(VENV)/bin/python
STAMP := $(VENV)/.mitsuba-ir-installed

.PHONY: demo test test-fast docs mutation setup clean

setup: $(STAMP)

$(STAMP): pyproject.toml tools/setup.sh
	@tools/setup.sh "$(VENV)"
	@touch "$@"

demo: $(STAMP)
	$(VENV)/bin/mitsuba-ir demo

# 2 worker processes (--dist load: a module fixture may be built in both; loadfile would rerun a crashed test
# on each replacement worker, an xdist 3.9 behaviour measured here); a worker killed by a
# crash fails the test it ran, by name, and is replaced: the run always reaches its summary line
test: $(STAMP)
	$(PY) -m pytest -q -n 2 --dist load --durations=15

# the inner loop: the unit and plugin tiers (tests/unit, tests/plugins; their renders, CLI runs and fits marked
# slow are left to `make test`), in a 90 s wall-time budget that tests/conftest.py enforces (exit 1 past it)
test-fast: $(STAMP)
	$(PY) -m pytest -q tests/unit tests/plugins -m "not slow" --budget-s 90

# the documentation site into site/ (mkdocs.yml; warnings are errors); open site/index.html
docs: $(STAMP)
	NO_MKDOCS_2_WARNING=1 $(VENV)/bin/mkdocs build --strict

# mutation testing of the camera noise, MTF and radiometry modules (minutes; not part of `make test`)
mutation: $(STAMP)
	$(PY) -m pip install -q "mutmut>=3.3,<4"
	rm -rf mutants
	$(VENV)/bin/mutmut run --max-children 2 || true
	$(VENV)/bin/mutmut results

clean:
	rm -rf "$(VENV)" build *.egg-info .pytest_cache .hypothesis mutants site
