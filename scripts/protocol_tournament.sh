#!/usr/bin/env bash
# The protocol's round robin (docs/protocol.md#the-round-robin: 100 races per pairing, 50 tracks ×
# both start orders, 1000 steps) of the three methods' checkpoints taken after one stage of a
# finished reproduce, one tournament per seed, in DIR/sK/. `reproduce --preset quick` races smaller
# round robins (20 races per pairing); this reruns a stage at the paper's size, on the same
# checkpoints. A thin wrapper of `harness compare --run RUN --stage N --no-references`, which writes
# the same DIR/sK/ as this script always has, plus the pooled leaderboard.
#
#   scripts/protocol_tournament.sh --run results/runs/quick --stage 60 --out DIR [--seeds N]
#                                  [--races 100] [--agent SPEC ...] [--harness PATH]
#
# --seeds defaults to the run's own number of seeds (its reproduce.json). Each --agent SPEC (an agent
# spec of `harness tournament`, e.g. "mine@external:python3 scripts/external_agent.py") joins every
# seed's round robin: your agent against the three trained methods, at the protocol's size.
set -euo pipefail
run=; stage=; out=; seeds=; races=100; harness=${HARNESS:-target/debug/harness}
args=()
while [ $# -gt 0 ]; do
  case "$1" in
    --run) run=$2; shift 2 ;;
    --stage) stage=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --seeds) seeds=$2; shift 2 ;;
    --races) races=$2; shift 2 ;;
    --agent) args+=(--agent "$2"); shift 2 ;;
    --harness) harness=$2; shift 2 ;;
    *) echo "unknown argument $1 (see the header of $0)" >&2; exit 2 ;;
  esac
done
if [ -z "$run" ] || [ -z "$stage" ] || [ -z "$out" ]; then
  echo "--run, --stage and --out are required (see the header of $0)" >&2; exit 2
fi
if [ ! -x "$harness" ]; then
  echo "$harness not found: build it with cargo build -p harness, or pass --harness" >&2
  exit 2
fi
if [ -n "$seeds" ]; then
  args+=(--seeds "$(seq -s, 0 $((seeds - 1)))")
fi
exec "$harness" compare --run "$run" --stage "$stage" --no-references --races-per-pairing "$races" \
  "${args[@]}" --out "$out"
