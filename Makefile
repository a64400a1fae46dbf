# Two commands for a fresh machine (see README): `make quickstart` and `make test`.
SHELL := /bin/bash
ENV := source scripts/env.sh

.PHONY: setup quickstart test lint
setup:
	@bash scripts/setup.sh

quickstart: setup
	@$(ENV) && pcd sweep configs/quickstart.yaml

test: setup
	@$(ENV) && python -m pytest -q tests

lint: setup
	@$(ENV) && ruff check .
