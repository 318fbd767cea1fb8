#!/usr/bin/env bash
# Create .venv (if needed) and install deckland into it with the given extras.
# Usage: source scripts/setup.sh [extras]    e.g. source scripts/setup.sh dev
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
extras="${1:-}"
if [ ! -x .venv/bin/python ]; then
  python3 -m venv .venv
fi
.venv/bin/python -m pip install --quiet --upgrade pip
constraints=()
case ",${extras}," in
  *,learn,*|*,sb3,*)
    # The CPU build of PyTorch; a plain `torch` requirement would pull a CUDA build, so
    # it is installed first and pinned while the rest (stable-baselines3 too) goes in.
    .venv/bin/python -m pip install --quiet "torch==2.13.0"
    pin="$(mktemp)"
    echo "torch==2.13.0" > "$pin"
    constraints=(-c "$pin") ;;
esac
if [ -n "$extras" ]; then
  .venv/bin/python -m pip install --quiet "${constraints[@]}" -e ".[${extras}]"
else
  .venv/bin/python -m pip install --quiet -e .
fi
