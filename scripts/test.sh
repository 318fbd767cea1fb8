#!/usr/bin/env bash
# Set everything up and run the lint, the test suite and the docs build (what CI runs).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh dev,learn,sb3,docs,video,ray
.venv/bin/ruff check .
.venv/bin/ruff format --check .
.venv/bin/python -m pytest -q
.venv/bin/mkdocs build --strict --site-dir build/site
