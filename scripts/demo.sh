#!/usr/bin/env bash
# Set everything up and run the main job on its built-in defaults: the shipped hierarchy
# (detection DQN -> descent DQN -> touchdown) and the classic pipeline land on the rolling
# and pitching vessel; report with figures, trajectory plots and videos in results/demo.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh learn,video
.venv/bin/deckland demo --out results/demo
echo "Landing demo report: results/demo/report.md"
