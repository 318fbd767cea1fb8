#!/usr/bin/env bash
# Train the shipped models on this CPU and ship them into the package, as they were made:
# every stage's settings are configs/<model>/stageN.toml (over the cpu preset), its run
# folder runs/<model>/stageN, and each model's notes configs/<model>/notes.json. Two runs
# go in parallel where the recipe had them so (one torch thread each).
# Stages 1-4 of the shipped models ran before the simulator's noise fix (docs/changelog),
# so a rerun gives other figures for them.
# A killed run resumes from its checkpoint: rerun this script.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh learn
d=.venv/bin/deckland

stage() {  # stage MODEL STAGE: train configs/MODEL/STAGE.toml into runs/MODEL/STAGE
  local out="runs/$1/$2" resume=()
  if [ -f "$out/checkpoint.pt" ]; then resume=(--resume); fi
  $d train --config "configs/$1/$2.toml" --out "$out" "${resume[@]}"
}

stage detection-multi stage1
stage detection-multi stage2 & stage descent-multi stage2 & wait
stage detection-marine stage3 & stage descent-multi stage3 & wait
stage descent-marine stage4
stage descent-multi stage5
for s in stage6 stage7 stage8 stage9; do stage detection-multi "$s"; done

ship() {  # ship MODEL STAGE
  $d register-model "$1" "runs/$1/$2" --notes "$(cat "configs/$1/notes.json")"
}
ship detection-multi stage9
ship descent-multi stage5
ship detection-marine stage3
ship descent-marine stage4
$d bench-models --out results/models

# The thesis's negative baseline, one DQN for the whole landing (not shipped; docs table).
stage landing-single stage1
$d bench --agents hierarchy,hierarchy-marine,runs/landing-single/stage1/model.safetensors \
  --suite landing --episodes 100 --out results/bench-landing
