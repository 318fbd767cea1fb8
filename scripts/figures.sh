#!/usr/bin/env bash
# Measure every figure of the README and the docs again from this checkout's code
# (docs/figures/*.md and the README's figure blocks; about half an hour on 2 cores).
# Extra arguments go to `deckland figures`, e.g. --only sea-states,speed.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh learn,video
.venv/bin/deckland figures "$@"
