# Two commands for a fresh machine (see README): `make quickstart` and `make test`.
SHELL := /bin/bash
ENV := source scripts/env.sh

.PHONY: setup quickstart test test-fast lint
setup:
	@bash scripts/setup.sh

quickstart: setup
	@$(ENV) && pcd sweep configs/quickstart.yaml

# Two pytest-xdist workers: the suite is CPU-bound on 2 cores, but one worker leaves a core idle whenever a
# test waits on a subprocess, Ray's start-up or a socket. Each worker starts Ray clusters of its own; two
# workers' clusters side by side passed every test in the four full runs measured (BENCHMARKS.md).
test: setup
	@$(ENV) && python -m pytest -q -n 2 --dist worksteal --durations=25 tests

# The fast tier: everything that needs neither rendering, nor a Ray cluster, nor the CLI end to end.
test-fast: setup
	@$(ENV) && python -m pytest -q -n 2 --dist worksteal -m "not sim and not e2e and not ray" tests

lint: setup
	@$(ENV) && ruff check .
