#!/usr/bin/env bash
# The protocol's round robin (docs/protocol.md#the-round-robin: 100 races per pairing, 50 tracks ×
# both start orders, 1000 steps) of the three methods' checkpoints taken after one stage of a
# finished reproduce, one tournament per seed. `reproduce --preset quick` races smaller round robins
# (20 races per pairing); this reruns a stage at the paper's size, on the same checkpoints.
#
#   scripts/protocol_tournament.sh --run results/runs/quick --stage 60 --out DIR [--seeds N]
#                                  [--races 100] [--agent SPEC ...] [--harness PATH]
#
# --seeds defaults to the run's own number of seeds (its reproduce.json). Each --agent SPEC (an agent
# spec of `harness tournament`, e.g. "mine@external:python3 scripts/external_agent.py") joins every
# seed's round robin: your agent against the three trained methods, at the protocol's size.
#
# Writes DIR/sK/ (races.csv, summary.csv, ratings, win matrix) for each seed K, with tournament seed
# 1000 + K; an interrupted tournament resumes when rerun with the same arguments. Prints each
# seed's summary. `results/reference/quick-r60-protocol/` is
#   scripts/protocol_tournament.sh --run results/runs/quick --stage 60 --out results/runs/quick-r60-protocol
set -euo pipefail
run=; stage=; out=; seeds=; races=100; extra=
harness=${HARNESS:-target/release/harness}
while [ $# -gt 0 ]; do
  case "$1" in
    --run) run=$2; shift 2 ;;
    --stage) stage=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --seeds) seeds=$2; shift 2 ;;
    --races) races=$2; shift 2 ;;
    --agent) extra="$extra,$2"; shift 2 ;;
    --harness) harness=$2; shift 2 ;;
    *) echo "unknown argument $1 (see the header of $0)" >&2; exit 2 ;;
  esac
done
if [ -z "$run" ] || [ -z "$stage" ] || [ -z "$out" ]; then
  echo "--run, --stage and --out are required (see the header of $0)" >&2; exit 2
fi
if [ ! -x "$harness" ]; then
  echo "$harness not found: build it with cargo build --release -p harness, or pass --harness" >&2
  exit 2
fi
preset=$(sed -n 's/^  "preset": "\(.*\)",$/\1/p' "$run/reproduce.json" 2>/dev/null | head -1 || true)
if [ -z "$preset" ]; then
  echo "$run/reproduce.json not found or unreadable: --run names a harness reproduce directory" >&2
  exit 2
fi
if [ -z "$seeds" ]; then
  seeds=$(sed -n 's/^  "seeds": \([0-9]*\),$/\1/p' "$run/reproduce.json" | head -1 || true)
fi
for ((k = 0; k < seeds; k++)); do
  t=$run/train
  agents="individual@checkpoint:$t/individual-s$k@$stage,joint@checkpoint:$t/joint-s$k@$stage,dlc@checkpoint:$t/dlc-s$k@$stage$extra"
  echo "== seed $k, stage $stage"
  "$harness" tournament --agents "$agents" --races-per-pairing "$races" --seed $((1000 + k)) \
    --max-steps 1000 --meta "preset=$preset" --meta "stage=$stage" --meta "replicate=$k" \
    --out "$out/s$k"
done
