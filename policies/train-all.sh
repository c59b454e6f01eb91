#!/usr/bin/env bash
# Trains every learned agent of the README's tables and the state-set study, in order, each
# resumable: run it again after an interruption and every run continues from its checkpoint
# (finished runs are skipped). Models and cards go to policies/models/ (a run whose bundled
# card came from another config, such as Enter Turn's stage 1 under stage 7's card, exports
# beside its checkpoint instead), run directories (checkpoints, curve.csv) to runs/, logs to
# runs/logs/.
#
#   bash policies/train-all.sh            # uses `cargo run --release`
#   PIRATE_BIN=/path/to/pirate bash policies/train-all.sh
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${PIRATE_BIN:-"cargo run --release --"}
mkdir -p runs/logs

train() { # config (under policies/configs/) [seed] [extra args…]
    local name=$1 seed=${2:-1}
    shift 2 || shift $#
    echo "== $name seed $seed ($(date -u +%H:%M:%S))"
    $BIN train --config "policies/configs/$name.toml" --seed "$seed" "$@" \
        > "runs/logs/$(basename "$name")-seed-$seed.log" 2>&1
    tail -n 2 "runs/logs/$(basename "$name")-seed-$seed.log"
}

# The comparison table's agents (exported to policies/models/).
train srl-kinematic 1
train hrl-visual-clamp-drive 1
train hrl-visual-enter-turn 1
# Enter Turn, stage 2 (it exports the bundled model): a curriculum stage from the committed
# checkpoint of stage 1 (its config's `start_from`, the run the bundled stage came from; point
# it at runs/hrl-visual-enter-turn/seed-1 to chain a fresh stage 1), on a host whose Enter Turn
# skips the turns before climbs in half of its tasks.
train experiments/hrl-visual-enter-turn-climb-roll 5 --run-dir runs/hrl-visual-enter-turn-climb-roll/seed-5
# Enter Turn, stages 6 and 7 (stage 7 exports the bundled model since 2026-12-24): each from
# the committed checkpoint of the stage before (its `start_from`; point it at the run
# directory above to chain fresh stages), exploration held for 10 steps, and in stage 7 half
# the episodes climb alignments.
train experiments/hrl-visual-enter-turn-held-noise 9 --run-dir runs/hrl-visual-enter-turn-held-noise/seed-9
train experiments/hrl-visual-enter-turn-climb-share 10 --run-dir runs/hrl-visual-enter-turn-climb-share/seed-10
train hrl-visual-exit-turn 1
train hrl-visual 1
train srl-visual 1
train hrl-simul 1

# An additional agent, not one of the paper's from-scratch rows: HRL VISUAL warm-started by
# behaviour cloning (DAgger) of the scripted experts, then fine-tuned by PPO.
train hrl-visual-bc-clamp-drive 1
train hrl-visual-bc-enter-turn 1
train hrl-visual-bc-exit-turn 1
train hrl-visual-bc 1
# The second DAgger pass: each skill cloned again among the first pass's clones.
train hrl-visual-bc2-clamp-drive 1
train hrl-visual-bc2-enter-turn 1
train hrl-visual-bc2-exit-turn 1
train hrl-visual-bc2 1

# The state-set study (paper Fig. 5): curves only, two seeds each.
for seed in 1 2; do
    for c in fig5-kinematic-static fig5-kinematic-dynamic fig5-visual-static fig5-visual-dynamic; do
        train "$c" "$seed" --no-export
    done
done
echo "== done ($(date -u +%H:%M:%S))"
