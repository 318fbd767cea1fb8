#!/usr/bin/env bash
# Set everything up and run the main job on its built-in defaults.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
.venv/bin/deckland fly --scenario usv-roll-pitch --seeds 4 --out results/demo
.venv/bin/deckland render --out results/render
.venv/bin/deckland episode --env deckland/Landing-v0 --agent random --platform usv-roll-pitch \
  --textures water-test --video results/render/episode.gif
echo "Landing report: results/demo/usv-roll-pitch/summary.md (plots, flight.mp4);"
echo "camera views: results/render/contact_sheet.png; a random agent: results/render/episode.gif"
