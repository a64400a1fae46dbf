# Two commands for a fresh machine (see README): `make quickstart` and `make test`.
SHELL := /bin/bash
ENV := source scripts/env.sh

.PHONY: setup quickstart test test-fast lint
setup:
	@bash scripts/setup.sh

quickstart: setup
	@$(ENV) && pcd sweep configs/quickstart.yaml

# Tests run side by side in 3 processes (pytest-xdist): most of a test's wall time is waiting on Ray,
# subprocesses and software rendering, not computing. conftest.py puts the longest ones first and
# `--dist load` hands tests out in that order as processes free up.
test: setup
	@$(ENV) && python -m pytest -q -n 3 --dist load tests

# The fast tier: everything that needs neither rendering, nor a Ray cluster, nor the CLI end to end.
test-fast: setup
	@$(ENV) && python -m pytest -q -n 2 -m "not sim and not e2e and not ray" tests

lint: setup
	@$(ENV) && ruff check .
