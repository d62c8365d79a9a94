#!/usr/bin/env bash
# Runs `harness reproduce --preset long` on one machine, one unit at a time, into
# results/reference/long/ (docs/protocol.md#the-long-run). Each seed's trainings run longest
# first (dlc, joint, individual), so a working session that ends cuts off the shortest unit;
# a cut-off training restarts from its last resume checkpoint, or from race 0 in a fresh clone
# (it is deterministic, so it gives the same rows). Finished units are skipped.
#
#   scripts/long/run.sh [--harness BIN] [UNIT...]     # default: every unit of the plan
#   nohup nice -n 10 scripts/long/run.sh > results/runs/long.log 2>&1 &
set -euo pipefail
cd "$(dirname "$0")/../.."
harness=target/debug/harness
if [[ "${1:-}" == "--harness" ]]; then
    harness=$2
    shift 2
fi
out=results/reference/long
units=("$@")
if [[ ${#units[@]} -eq 0 ]]; then
    mapfile -t plan < <("$harness" reproduce --preset long --plan | awk '{print $2}')
    for k in 0 1 2 3 4; do
        units+=("train:dlc:s$k" "train:joint:s$k" "train:individual:s$k")
    done
    for u in "${plan[@]}"; do
        [[ $u == train:* ]] || units+=("$u")
    done
fi
for u in "${units[@]}"; do
    start=$(date +%s)
    echo "== $u start $(date -u +%FT%TZ)"
    "$harness" reproduce --preset long --out "$out" --unit "$u" --log
    echo "== $u done in $(($(date +%s) - start)) s"
done
