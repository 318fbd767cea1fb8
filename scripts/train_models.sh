#!/usr/bin/env bash
# Train the networks from nothing, each by its recipe configs/<model>/recipe.toml:
#   pre-train the trunk on labelled frames (runs/<model>/trunk.safetensors), then train
#   (runs/<model>/run), one network at a time on all cores; then report their minutes and
#   validation curves (deckland recipes).
#   ppo-marine, named only, is trained by deckland train-sb3 from its recipe
#   configs/sb3-ppo-sea/recipe.toml into runs/sb3-ppo-sea/run (seed K: runs/sb3-ppo-sea/seedK).
# Usage: bash scripts/train_models.sh [MODEL ...]   (default: the seven DQNs, as listed below)
#        SEEDS=3 bash scripts/train_models.sh detection-multi   (seeds 1, 2 in runs/<model>/seedK)
# Each DQN run's seconds go to minutes.txt in its folder (a PPO run's to its summary.json).
# A killed run resumes from its checkpoint: rerun the script. Shipping a run is a separate
# step (docs: training).
set -euo pipefail
cd "$(dirname "$0")/.."
models=("$@")
if [ ${#models[@]} -eq 0 ]; then
  models=(detection-multi descent-multi detection-marine descent-marine centring-marine detection-single descent-single)
fi
SB3_RECIPE=configs/sb3-ppo-sea/recipe.toml
for model in "${models[@]}"; do
  if [ "$model" != ppo-marine ] && { [ "configs/$model/recipe.toml" = "$SB3_RECIPE" ] || [ ! -f "configs/$model/recipe.toml" ]; }; then
    echo "train_models.sh: $model is not a model with a recipe (configs/MODEL/recipe.toml); models: $(ls configs/*/recipe.toml | grep -v "$SB3_RECIPE" | cut -d/ -f2 | tr '\n' ' ')ppo-marine" >&2
    exit 2
  fi
done
extras=learn
if [[ " ${models[*]} " == *" ppo-marine "* ]]; then extras=learn,sb3; fi
bash scripts/setup.sh "$extras"
d=.venv/bin/deckland
seeds="${SEEDS:-1}"

dqns=()
for model in "${models[@]}"; do
  if [ "$model" = ppo-marine ]; then
    for ((seed = 0; seed < seeds; seed++)); do
      out=runs/sb3-ppo-sea/run
      if [ "$seed" -gt 0 ]; then out="runs/sb3-ppo-sea/seed$seed"; fi
      if [ ! -f "$out/summary.json" ]; then
        resume=()
        if [ -f "$out/config.json" ]; then resume=(--resume); fi
        $d train-sb3 --config "$SB3_RECIPE" --seed "$seed" --out "$out" "${resume[@]}"
      fi
      echo "ppo-marine seed $seed: $out; its validation: $d bench --agents sb3:$out/model.zip --suite sea-landing --split validation"
    done
    continue
  fi
  dqns+=("$model")
  for ((seed = 0; seed < seeds; seed++)); do
    out="runs/$model"
    if [ "$seed" -gt 0 ]; then out="runs/$model/seed$seed"; fi
    mkdir -p "$out"
    start=$SECONDS
    if [ ! -f "$out/trunk.json" ]; then  # written after the trunk: both are there
      $d pretrain-trunk --config "configs/$model/recipe.toml" --seed "$seed" \
        --frames 20000 --updates 2000 --out "$out/trunk.safetensors"
    fi
    trunk_s=$((SECONDS - start))
    if [ ! -f "$out/run/summary.json" ]; then
      resume=()
      # A run killed before its first checkpoint restarts cleanly under --resume too.
      if [ -f "$out/run/config.json" ]; then resume=(--resume); fi
      $d train --config "configs/$model/recipe.toml" --seed "$seed" \
        --init-trunk-from "$out/trunk.safetensors" --out "$out/run" "${resume[@]}"
    fi
    echo "$model seed $seed: trunk ${trunk_s} s, total $((SECONDS - start)) s (this invocation)" \
      | tee -a "$out/minutes.txt"
  done
done
if [ ${#dqns[@]} -gt 0 ]; then $d recipes "${dqns[@]}" --seeds "$seeds"; fi
