#!/usr/bin/env bash
# The interrupt campaign, from Python: `mcr_bench.compare` in a child interpreter is sent SIGINT
# after a random delay, trial after trial, each trial resuming the last one's directory, until one
# finishes. Each interrupted child must die of its KeyboardInterrupt within 5 s of the signal and
# leave no temp file; the finished directory's races.csv, leaderboard.csv and improvement.csv must
# equal those of an uninterrupted run, byte for byte. Then a VectorEnv is stepped while SIGINT
# arrives, and every interrupted step must hand over its result with no step skipped.
# Run by hand (not by CI; python/tests/test_interrupts.py is CI's):
#   scripts/chaos/interrupt_python.sh [--python PATH] [--max-trials N]
set -euo pipefail
python=python3
max_trials=30
while [ $# -gt 0 ]; do
  case "$1" in
    --python) python="$2"; shift 2 ;;
    --max-trials) max_trials="$2"; shift 2 ;;
    *) echo "usage: $0 [--python PATH] [--max-trials N]" >&2; exit 2 ;;
  esac
done
"$python" -c "import mcr_bench" 2>/dev/null || { echo "$python cannot import mcr_bench (pip install ./python, or --python PATH)" >&2; exit 2; }
case "$max_trials" in ''|*[!0-9]*) echo "--max-trials must be a non-negative integer, got $max_trials" >&2; exit 2 ;; esac
dir=$(mktemp -d /tmp/mcr-interrupt.XXXXXX)
trap 'rm -rf "$dir"' EXIT
run='import sys, mcr_bench; mcr_bench.compare({"pp": "pure-pursuit"}, seeds=[0], races_per_pairing=4, max_steps=400, out=sys.argv[1])'
"$python" -c "$run" "$dir/reference"
problems=0
trial=0
finished=0
while [ "$trial" -lt "$max_trials" ]; do
  trial=$((trial + 1))
  delay=$(awk -v s="$RANDOM" 'BEGIN { srand(s); printf "%.2f", 0.5 + 2.5 * rand() }')
  # A script's background job starts with SIGINT ignored (POSIX); give it the default, as a
  # terminal's foreground job has.
  env --default-signal=INT "$python" -c "$run" "$dir/victim" 2> "$dir/err" &
  pid=$!
  sleep "$delay"
  if ! kill -INT "$pid" 2>/dev/null; then
    wait "$pid" && { finished=1; echo "trial $trial: finished before the signal"; break; }
    echo "trial $trial: failed without a signal"; cat "$dir/err"; problems=$((problems + 1)); break
  fi
  sent=$(date +%s.%N)
  rc=0
  wait "$pid" || rc=$?
  took=$(awk -v a="$sent" -v b="$(date +%s.%N)" 'BEGIN { printf "%.2f", b - a }')
  if [ "$rc" -eq 0 ]; then
    finished=1; echo "trial $trial: finished as the signal came ($took s)"; break
  fi
  if ! grep -q KeyboardInterrupt "$dir/err"; then
    echo "trial $trial: exit $rc without a KeyboardInterrupt"; cat "$dir/err"; problems=$((problems + 1))
  fi
  if awk -v t="$took" 'BEGIN { exit !(t > 5) }'; then
    echo "trial $trial: the interrupt took $took s"; problems=$((problems + 1))
  fi
  tmp=$(find "$dir/victim" -name '.*.tmp' | head -1)
  [ -z "$tmp" ] || { echo "trial $trial: left $tmp"; problems=$((problems + 1)); }
  echo "trial $trial: SIGINT after $delay s, KeyboardInterrupt $took s later, $(($(wc -l < "$dir/victim/s0/races.csv" 2>/dev/null || echo 1) - 1)) race rows kept"
done
if [ "$finished" -eq 0 ]; then
  "$python" -c "$run" "$dir/victim"
fi
for f in s0/races.csv leaderboard.csv improvement.csv; do
  cmp -s "$dir/reference/$f" "$dir/victim/$f" || { echo "$f differs from the uninterrupted run"; problems=$((problems + 1)); }
done
"$python" - <<'PY' || problems=$((problems + 1))
import signal, numpy as np, mcr_bench
env = mcr_bench.VectorEnv(256, 2, threads=1)
act = np.tile(np.array([0.0, 0.5, 0.0], np.float32), (256, 2, 1))
env.reset(seed=0)
step, handed, outside, lost = 0, 0, 0, 0
signal.signal(signal.SIGALRM, signal.default_int_handler)
for k in range(40):
    infos = None
    try:
        signal.setitimer(signal.ITIMER_REAL, 0.002 + 0.001 * (k % 20))
        try:
            infos = env.step(act)[4]
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0)
    except KeyboardInterrupt as e:
        if hasattr(e, "step_result"):
            infos, handed = e.step_result[4], handed + 1
        else:
            outside += 1  # it landed in Python code around the step: resynchronise below
    if infos is None:
        step = None
        continue
    got = int(infos["step"][0])
    lost += step is not None and got != step + 1
    step = got
print(f"vector env: of 40 steps, {handed} interrupted and handed over, {outside} interrupted "
      f"outside the step, {lost} skipped")
raise SystemExit(1 if lost else 0)
PY
echo "$trial trial(s), $problems problem(s)"
[ "$problems" -eq 0 ]
