#!/usr/bin/env bash
# Train the four shipped models on this CPU (cpu preset) and ship them into the package,
# exactly as the shipped ones were made (two runs in parallel, one torch thread each).
# Stages 1-4 of the shipped models ran before the simulator's noise fix (2026-12-13),
# and before the bounded values / weight average / best-evaluation selection, so a rerun
# gives other (not worse, by the stage-5 measurements) figures.
# A killed run resumes from its checkpoint: rerun this script.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh learn
d=.venv/bin/deckland
mkdir -p runs
printf 'torch_threads = 1\n' > runs/one-thread.toml
one=(--config runs/one-thread.toml)
resume() { if [ -f "$1/checkpoint.pt" ]; then echo --resume; fi; }
marine=(--textures water-train --eval-textures water-test --platform usv-static)

# Stage 1 (2 threads): detection from scratch, without the offset head (added later).
printf 'torch_threads = 2\noffset_weight = 0.0\n' > runs/stage1.toml
$d train detection --out runs/detection-multi --steps 60000 --config runs/stage1.toml \
  $(resume runs/detection-multi)
# Stage 2, in parallel: detection continues; the descent starts from the detection net.
# (The shipped descent-multi stage 2 ran with the expert's earlier fixed 0.35 m descent
# zone; this script now uses the height-scaled one throughout.)
$d train detection --out runs/detection-multi2 --steps 48000 "${one[@]}" \
  --init-from runs/detection-multi/model.pt $(resume runs/detection-multi2) &
$d train descent --out runs/descent-multi --steps 44000 "${one[@]}" \
  --init-from runs/detection-multi/model.pt $(resume runs/descent-multi) &
wait
# Stage 3, in parallel: the marine detection (water textures, fixed deck) and the descent
# again with the height-scaled expert.
$d train detection --out runs/detection-marine --steps 30000 "${marine[@]}" "${one[@]}" \
  --init-from runs/detection-multi2/model.pt $(resume runs/detection-marine) &
$d train descent --out runs/descent-multi2 --steps 36000 "${one[@]}" \
  --init-from runs/descent-multi/model.pt $(resume runs/descent-multi2) &
wait
# Stage 4: the marine descent.
$d train descent --out runs/descent-marine --steps 26000 "${marine[@]}" \
  --init-from runs/descent-multi2/model.pt $(resume runs/descent-marine)
# Stage 5: the land descent again, from the marine one (it scored 0.82-0.87 on land
# unseen), with a small learning rate and frequent evaluations; model.pt is the best one
# (land descent training collapses after ~1000 updates: the selection keeps the peak).
printf 'torch_threads = 1\nlr = 1e-4\nprefill = 8000\neval_every = 800\n' > runs/descent-finetune.toml
$d train descent --out runs/descent-multi5 --steps 10400 --config runs/descent-finetune.toml \
  --init-from runs/descent-marine/model.pt $(resume runs/descent-multi5)
# Stage 6: the land detection again, with DQfD's pre-training: a 150k-step expert
# pre-fill, 10k updates on those demonstrations alone, then 20k steps of DQN; from the
# stage-2 net (DQN alone had plateaued at 0.75-0.80 on validation after the noise fix).
printf 'prefill = 150000\npretrain_updates = 10000\nreplay_capacities = [40000, 20000, 160000]\ntorch_threads = 2\n' > runs/detection-pretrain.toml
$d train detection --out runs/detection-multi7 --steps 170000 --config runs/detection-pretrain.toml \
  --init-from runs/detection-multi2/model.pt $(resume runs/detection-multi7)
# Stage 7: the 14 training grounds where the pad hardly stands out from 20 m listed three
# times (configs/detection-hard.toml), a fresh pre-fill and pre-training, from stage 6.
$d train detection --out runs/detection-multi8 --steps 170000 --config configs/detection-hard.toml \
  --init-from runs/detection-multi7/model.pt $(resume runs/detection-multi8)
# Stage 8: the same with standardised frames (input_norm = "frame"), from stage 7.
$d train detection --out runs/detection-multi10 --steps 170000 --config configs/detection-frame.toml \
  --init-from runs/detection-multi8/model.pt $(resume runs/detection-multi10)
# Stage 9: 30 % of the episodes start at 10-20 m (configs/detection-heights.toml), from
# stage 8; shipped with the 0.3 trigger margin and the eight-view symmetry averaging.
$d train detection --out runs/detection-multi14 --steps 110000 --config configs/detection-heights.toml \
  --init-from runs/detection-multi10/model.pt $(resume runs/detection-multi14)
$d register-model detection-multi runs/detection-multi14 --notes "$(cat configs/detection-multi.notes.json)"
$d register-model descent-multi runs/descent-multi5 --notes "$(cat configs/descent-multi.notes.json)"
$d register-model detection-marine runs/detection-marine --notes "$(cat configs/detection-marine.notes.json)"
$d register-model descent-marine runs/descent-marine --notes "$(cat configs/descent-marine.notes.json)"
$d bench-models --out results/models
# The thesis's negative baseline, one DQN for the whole landing (not shipped; README table).
printf 'torch_threads = 1\neval_every = 4000\neval_episodes = 32\n' > runs/landing.toml
$d train landing --out runs/landing-single --steps 118000 --config runs/landing.toml \
  $(resume runs/landing-single)
$d bench --agents hierarchy,hierarchy-marine,runs/landing-single/model.pt --suite landing \
  --episodes 100 --out results/bench-landing
