#!/usr/bin/env bash
# The long checks that the test suite leaves out: slow learning tests and the speed benchmark.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh dev,learn
.venv/bin/python -m pytest -q -m slow --timeout 7200  # learning tests run long; the suite's 300 s limit is for the rest
.venv/bin/deckland bench-speed --updates
