#!/usr/bin/env bash
# How wide is wide enough (issue 16): the land detection's wide-ground experiment
# (configs/experiments/detection-wide.toml) trained on wide<W>-train at each width W (%),
# then scored on grounds training never draws: held-out generator seeds (wide-validation)
# and an unseen family (wide-unseen). Resume-safe: a finished width is skipped.
#   bash scripts/width_curve.sh [W ...]      (default: 0 50 100 25)
set -euo pipefail
cd "$(dirname "$0")/.."
d="${DECKLAND:-.venv/bin/deckland}"
widths=("$@")
if [ ${#widths[@]} -eq 0 ]; then widths=(0 50 100 25); fi
config=configs/experiments/detection-wide.toml
for w in "${widths[@]}"; do
  out="runs/experiments/width/W$w"
  mkdir -p "$out"
  if [ ! -f "$out/trunk.json" ]; then
    $d pretrain-trunk --config "$config" --textures "wide$w-train" \
      --frames 20000 --updates 2000 --out "$out/trunk.safetensors"
  fi
  if [ ! -f "$out/run/summary.json" ]; then
    resume=()
    if [ -f "$out/run/config.json" ]; then resume=(--resume); fi
    $d train --config "$config" --textures "wide$w-train" \
      --init-trunk-from "$out/trunk.safetensors" --out "$out/run" "${resume[@]}"
  fi
  for grounds in wide-validation wide-unseen; do
    if [ ! -f "$out/$grounds.json" ]; then
      # The validation split's seeds (deckland.bench.suites.VALIDATION_SEED).
      $d eval "$out/run/model.safetensors" --textures "$grounds" --seed 50000 \
        --episodes 100 --json > "$out/$grounds.json.part"
      mv "$out/$grounds.json.part" "$out/$grounds.json"
    fi
  done
done
# The table and the plots of every width on disk.
"${PYTHON:-.venv/bin/python}" scripts/width_curve_report.py
