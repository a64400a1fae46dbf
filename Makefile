# Two commands for a fresh machine (see README): `make quickstart` and `make test`.
SHELL := /bin/bash
ENV := source scripts/env.sh

.PHONY: setup quickstart test test-fast lint
setup:
	@bash scripts/setup.sh

quickstart: setup
	@$(ENV) && pcd sweep configs/quickstart.yaml

test: setup
	@$(ENV) && python -m pytest -q --durations=25 tests

# The fast tier: everything that needs neither rendering, nor a Ray cluster, nor the CLI end to end.
test-fast: setup
	@$(ENV) && python -m pytest -q -m "not sim and not e2e and not ray" tests

lint: setup
	@$(ENV) && ruff check .
