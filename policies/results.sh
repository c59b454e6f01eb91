#!/usr/bin/env bash
# Builds the README's learning results: copies the curve.csv of each bundled model's run and of
# the state-set study's runs (policies/train-all.sh) to docs/results/curves/, plots the
# state-set study (paper Fig. 5) and the training curves, and writes the comparison tables
# (evaluation pipe, and unseen networks from seed 100 on: evaluation seeds, never trained or
# tuned on) to docs/results/.
#
#   bash policies/results.sh                # uses `cargo run --release`
#   PIRATE_BIN=/path/to/pirate bash policies/results.sh
#   SKIP_TABLE=1 bash policies/results.sh   # curves and plots only (the tables take about an hour)
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${PIRATE_BIN:-"cargo run --release --"}
out=docs/results
mkdir -p "$out/curves"

# The run directory of bundled model $1: the one its card's training command names, else
# `pirate train`'s default.
run_of() {
    local dir
    dir=$(grep -o -- '--run-dir [^ "]*' "policies/models/$1.json" 2>/dev/null | cut -d' ' -f2 || true)
    echo "${dir:-runs/$1/seed-1}"
}
# The config a bundled model $1 was trained with (its card's), without directory and suffix.
config_of() {
    grep -o 'policies/configs/[^ "]*\.toml' "policies/models/$1.json" | head -n 1 | xargs basename -s .toml
}

# The training seed of bundled model $1 (its card's).
seed_of() {
    grep -o '"seed": [0-9]*' "policies/models/$1.json" | head -n 1 | grep -o '[0-9]*$'
}
# Each run once (an HRL SIMUL run's master and three skill cards name the same run).
declare -A copied=()
for card in policies/models/*.json; do
    name=$(basename "$card" .json)
    run=$(run_of "$name")
    if [ -f "$run/curve.csv" ] && [ -z "${copied[$run]:-}" ]; then
        cp "$run/curve.csv" "$out/curves/$(config_of "$name")-seed-$(seed_of "$name").csv"
        copied[$run]=1
    fi
done
for run in runs/fig5-*/seed-*; do
    [ -f "$run/curve.csv" ] || continue
    cp "$run/curve.csv" "$out/curves/$(basename "$(dirname "$run")")-$(basename "$run").csv"
done

# Plotted from the copies, so a clone without the runs (they are not committed) still plots.
seeds() { echo "$out/curves/$1-seed-1.csv,$out/curves/$1-seed-2.csv"; }
for set in static dynamic; do
    $BIN train plot --title "SRL on $set-3-junction: episode reward (mean ± std, 2 seeds)" \
        --group "kinematic=$(seeds fig5-kinematic-$set)" --group "visual=$(seeds fig5-visual-$set)" \
        --out "$out/fig5-$set.png"
    $BIN train plot --column mean_distance_m --title "SRL on $set-3-junction: distance from the entry (m)" \
        --group "kinematic=$(seeds fig5-kinematic-$set)" --group "visual=$(seeds fig5-visual-$set)" \
        --out "$out/fig5-$set-distance.png"
done

# Training on dynamic-5-junction of the comparison table's learned agents whose runs are here
# (not hrl-visual's master: its curve counts master decisions, not environment steps).
groups=()
for agent in srl-kinematic srl-visual hrl-simul; do
    run=$(run_of "$agent")
    if [ -f "$run/curve.csv" ]; then groups+=(--group "$agent=$run"); fi
done
$BIN train plot --column mean_distance_m --title "dynamic-5-junction: distance from the entry (m), seed 1" \
    "${groups[@]}" --out "$out/training-dynamic-5.png"
# HRL VISUAL's skills, each on its own stretches: the share of stretches reaching its goal
# (each update's share over its last 20 stretches, averaged over 20 updates).
$BIN train plot --column success_rate --smooth 20 \
    --title "HRL VISUAL skills: stretches ending at the skill's goal, bundled runs" \
    --group "Clamp Drive=$(run_of hrl-visual-clamp-drive)" \
    --group "Enter Turn=$(run_of hrl-visual-enter-turn)" \
    --group "Exit Turn=$(run_of hrl-visual-exit-turn)" \
    --out "$out/training-skills.png"

[ -n "${SKIP_TABLE:-}" ] && exit 0
$BIN table --agents scripted,naive-drive,srl-kinematic,srl-visual,hrl-simul,hrl-visual \
    --out "$out/table.md"
# Each HRL VISUAL skill alone, the other two scripted under the scripted master.
$BIN table --agents hrl-visual-clamp-drive,hrl-visual-enter-turn,hrl-visual-exit-turn \
    --out "$out/table-skills.md"
# The additional, warm-started agent (behaviour cloning of the scripted experts, then PPO),
# in a table of its own so that it is never mistaken for one of the paper's rows.
$BIN table --agents hrl-visual-bc,hrl-visual-bc2 --out "$out/table-bc.md"
