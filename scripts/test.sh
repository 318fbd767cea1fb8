#!/usr/bin/env bash
# Set everything up and run the lint and the test suite (what CI runs).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh dev,learn,sb3
.venv/bin/ruff check deckland tests
.venv/bin/python -m pytest -q
