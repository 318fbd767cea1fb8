#!/usr/bin/env bash
# Train the four shipped models on this CPU (cpu preset) and ship them into the package.
# Each run resumes from its checkpoint if it was killed: rerun this script.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh learn
d=.venv/bin/deckland
resume() { [ -f "$1/checkpoint.pt" ] && echo --resume || true; }
$d train detection --out runs/detection-multi --steps 60000 $(resume runs/detection-multi)
$d register-model detection-multi runs/detection-multi
# The descent starts from the detection network: its features already find the pad.
$d train descent --out runs/descent-multi --steps 44000 \
  --init-from runs/detection-multi/model.pt $(resume runs/descent-multi)
$d register-model descent-multi runs/descent-multi
# Marine models: the water training textures on a fixed deck (as the thesis), fine-tuned
# from the land models.
$d train detection --out runs/detection-marine --steps 32000 --textures water-train \
  --eval-textures water-test --platform usv-static \
  --init-from runs/detection-multi/model.pt $(resume runs/detection-marine)
$d register-model detection-marine runs/detection-marine
$d train descent --out runs/descent-marine --steps 32000 --textures water-train \
  --eval-textures water-test --platform usv-static \
  --init-from runs/descent-multi/model.pt $(resume runs/descent-marine)
$d register-model descent-marine runs/descent-marine
$d bench-models --out results/models
