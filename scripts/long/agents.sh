#!/usr/bin/env bash
# The long reference's baseline set (docs/dlc.md#weights-files): each finished training's race-500
# weights exported to results/reference/long/agents/METHOD-sK.safetensors, where `baseline:long:…`
# and `harness compare --baselines long` find them. An export is the stage's weights file byte for
# byte, so git stores it once. Trainings not yet finished are skipped; rerunning changes nothing.
#
#   scripts/long/agents.sh [--harness BIN]
set -euo pipefail
cd "$(dirname "$0")/../.."
harness=target/debug/harness
[[ ${1:-} == --harness ]] && harness=$2
out=results/reference/long
mkdir -p "$out/agents"
for m in dlc joint individual; do
    for k in 0 1 2 3 4; do
        dir=$out/train/$m-s$k
        [[ -s $dir/train.csv && ! -e $dir/checkpoints/resume.ckpt && -e $dir/checkpoints/ckpt-00500.safetensors ]] || continue
        dst=$out/agents/$m-s$k.safetensors
        if ! cmp -s "$dir/checkpoints/ckpt-00500.safetensors" "$dst"; then
            "$harness" export --checkpoint "$dir@500" --out "$dst"
        fi
    done
done
