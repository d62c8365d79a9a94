#!/usr/bin/env bash
# A random-kill campaign of `harness reproduce --preset smoke`: for each trial, start the run,
# kill -9 it after a random delay, rerun, and repeat until a run finishes on its own; then compare
# every CSV with a clean run's (wall-clock columns aside) and look for leftover temp files.
# Run by hand (not by CI):  scripts/chaos/kill_reproduce.sh --kills 50 [--harness PATH] [--dir DIR]
set -euo pipefail
kills=50
harness=target/debug/harness
dir=$(mktemp -d /tmp/mcr-chaos.XXXXXX)
while [ $# -gt 0 ]; do
  case "$1" in
    --kills) kills="$2"; shift 2 ;;
    --harness) harness="$2"; shift 2 ;;
    --dir) dir="$2"; shift 2 ;;
    *) echo "usage: $0 [--kills N] [--harness PATH] [--dir DIR]" >&2; exit 2 ;;
  esac
done
[ -x "$harness" ] || { echo "no harness at $harness (cargo build -p harness, or --harness PATH)" >&2; exit 2; }
case "$kills" in ''|*[!0-9]*) echo "--kills must be a non-negative integer, got $kills" >&2; exit 2 ;; esac

# The CSVs of a run with wall-clock columns blanked, one "path: content" stream.
fingerprint() {
  (cd "$1" && find . -name '*.csv' | sort | while read -r f; do
    echo "== $f"
    if [ "$(basename "$f")" = train.csv ]; then cut -d, -f1-13 "$f"; else cat "$f"; fi
  done)
}

run() { "$harness" reproduce --preset smoke --out "$1" >/dev/null 2>&1; }

ref="$dir/clean"
run "$ref"
fingerprint "$ref" > "$dir/clean.txt"
ok=0
landed=0
for trial in $(seq 1 "$kills"); do
  out="$dir/run"
  rm -rf "$out"
  # One kill at a random point (0-6 s: a smoke run takes about 6 s), then reruns until it finishes.
  "$harness" reproduce --preset smoke --out "$out" >/dev/null 2>&1 &
  pid=$!
  sleep "$(awk -v s="$RANDOM" 'BEGIN { srand(s); printf "%.2f", rand() * 6 }')"
  if kill -9 "$pid" 2>/dev/null; then landed=$((landed + 1)); fi
  wait "$pid" 2>/dev/null || true
  if ! run "$out"; then
    echo "trial $trial: the rerun failed:" >&2
    "$harness" reproduce --preset smoke --out "$out" >&2 || true
    continue
  fi
  fingerprint "$out" > "$dir/run.txt"
  temps=$(find "$out" -name '*.tmp' | wc -l)
  if cmp -s "$dir/clean.txt" "$dir/run.txt" && [ "$temps" -eq 0 ]; then
    ok=$((ok + 1))
  else
    echo "trial $trial: differs from the clean run or left $temps temp file(s)" >&2
    diff "$dir/clean.txt" "$dir/run.txt" | head -5 >&2 || true
  fi
done
echo "{\"kills\": $kills, \"kills_that_hit_a_running_process\": $landed, \"identical_resumes\": $ok, \"dir\": \"$dir\"}"
[ "$ok" -eq "$kills" ]
