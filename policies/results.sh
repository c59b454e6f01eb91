#!/usr/bin/env bash
# Builds the README's learning results from the runs of policies/train-all.sh: copies each
# run's curve.csv to docs/results/curves/, plots the state-set study (paper Fig. 5) and the
# HRL training curves, and writes the comparison table docs/results/table.md.
#
#   bash policies/results.sh                # uses `cargo run --release`
#   PIRATE_BIN=/path/to/pirate bash policies/results.sh
#   SKIP_TABLE=1 bash policies/results.sh   # curves and plots only (the tables take ~50 min)
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${PIRATE_BIN:-"cargo run --release --"}
out=docs/results
mkdir -p "$out/curves"
for run in runs/*/seed-*; do
    [ -f "$run/curve.csv" ] || continue
    name=$(basename "$(dirname "$run")")
    cp "$run/curve.csv" "$out/curves/$name-$(basename "$run").csv"
done
seeds() { echo "runs/$1/seed-1,runs/$1/seed-2"; }
for set in static dynamic; do
    $BIN train plot --title "SRL on $set-3-junction: episode reward (mean ± std, 2 seeds)" \
        --group "kinematic=$(seeds fig5-kinematic-$set)" --group "visual=$(seeds fig5-visual-$set)" \
        --out "$out/fig5-$set.png"
    $BIN train plot --column mean_distance_m --title "SRL on $set-3-junction: distance from the entry (m)" \
        --group "kinematic=$(seeds fig5-kinematic-$set)" --group "visual=$(seeds fig5-visual-$set)" \
        --out "$out/fig5-$set-distance.png"
done
$BIN train plot --column mean_distance_m --title "dynamic-5-junction: distance from the entry (m), seed 1" \
    --group "SRL VISUAL=runs/srl-visual/seed-1" --group "SRL kinematic=runs/srl-kinematic/seed-1" \
    --group "HRL SIMUL=runs/hrl-simul/seed-1" \
    --out "$out/training-dynamic-5.png"
[ -n "${SKIP_TABLE:-}" ] && exit 0
$BIN table --agents scripted,naive-drive,srl-kinematic,srl-visual,hrl-simul,hrl-visual \
    --out "$out/table.md"
# The additional, warm-started agent (behaviour cloning of the scripted experts, then PPO),
# in a table of its own so that it is never mistaken for one of the paper's rows.
$BIN table --agents hrl-visual-bc,hrl-visual-bc2 --out "$out/table-bc.md"
