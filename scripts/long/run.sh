#!/usr/bin/env bash
# Runs `harness reproduce --preset long` on one machine, one unit at a time, into
# results/reference/long/ (docs/protocol.md#the-long-run). Each seed's trainings run longest
# first (dlc, joint, individual), so a working session that ends cuts off the shortest unit;
# a cut-off training restarts from its last resume checkpoint, or from race 0 in a fresh clone
# (it is deterministic, so it gives the same rows). Finished units are skipped, and so is an
# evaluation unit of a seed whose three trainings are not all done. A finished training's weights
# go into the long baseline set (scripts/long/agents.sh).
#
# With `--until HH:MM` (UTC) a unit starts only if its expected length (below; the measured times
# are in docs/experiments.md#the-long-run) ends before then, so a session's end cuts off none.
#
#   scripts/long/run.sh [--harness BIN] [--until HH:MM] [UNIT...]   # default: every unit of the plan
#   nohup nice -n 10 scripts/long/run.sh --until 06:30 > results/runs/long.log 2>&1 &
set -euo pipefail
cd "$(dirname "$0")/../.."
harness=target/debug/harness
until_s=""
while [[ $# -gt 0 ]]; do
    case "$1" in
        --harness) harness=$2; shift 2 ;;
        --until) until_s=$(date -u -d "$2" +%s); shift 2 ;;
        *) break ;;
    esac
done
# Whether a training unit is finished (pruned: rows, no resume checkpoint); its rerun is instant.
finished() {
    local dir
    case "$1" in
        train:*:*) IFS=: read -r _ m k <<< "$1"; dir="$out/train/$m-$k" ;;
        *) return 1 ;;
    esac
    [[ -s $dir/train.csv && ! -e $dir/checkpoints/resume.ckpt ]]
}
# Whether seed $1's three trainings are finished: its evaluation units race their checkpoints.
trained() {
    local m
    for m in dlc joint individual; do finished "train:$m:$1" || return 1; done
}
# The seed (sK) whose checkpoints an evaluation unit races; empty for trainings, the report and
# `references:sK` (the references alone and against each other).
seed_of() {
    case "$1" in
        tournament:*|references:*:*) cut -d: -f2 <<< "$1" ;;
        single:*) cut -d: -f3 <<< "$1" ;;
    esac
}
# Minutes a unit takes on a 2-core machine, rounded up from the measured ones.
minutes() {
    case "$1" in
        train:dlc:*) echo 140 ;;
        train:joint:*) echo 100 ;;
        train:individual:*) echo 60 ;;
        tournament:*) echo 2 ;;
        references:*:*) echo 2 ;;
        *) echo 1 ;;
    esac
}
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
    k=$(seed_of "$u")
    if [[ -n $k ]] && ! trained "$k"; then
        echo "== $u skipped: seed $k's trainings are not all done"
        continue
    fi
    if [[ -n $until_s ]] && ! finished "$u" && (( start + $(minutes "$u") * 60 > until_s )); then
        echo "== $u skipped: $(minutes "$u") min would end after --until"
        continue
    fi
    echo "== $u start $(date -u +%FT%TZ)"
    "$harness" reproduce --preset long --out "$out" --unit "$u" --log
    echo "== $u done in $(($(date +%s) - start)) s"
    # A finished training's race-500 weights join the long baseline set.
    [[ $u == train:* ]] && scripts/long/agents.sh --harness "$harness"
done
