#!/usr/bin/env bash
# The GPU check, for a machine with one GPU (docs/dlc.md#devices; under 8 minutes there): builds
# the harness with burn's wgpu backend, prints `vulkaninfo --summary`, then times the train step of
# each method on the GPU, in burn (`bench-train --device wgpu`) and in PyTorch
# (`scripts/reference/torch_train_step.py --device cuda`, the same step), and prints one JSON line
# per measurement: seconds per train step and peak GPU memory (nvidia-smi's, sampled every 100 ms,
# where it exists; burn's wgpu allocator is not visible otherwise).
#
#   scripts/gpu/check.sh [--preset paper] [--steps 3] [--harness BIN] [--python PY]
#
# --harness skips the build and uses BIN (a harness built with `--features gpu`); --python is the
# interpreter that has torch (default python3). Without a GPU, on Mesa's lavapipe, `--preset smoke`
# runs the same script end to end (PyTorch then reports that it sees no CUDA device).
set -uo pipefail
cd "$(dirname "$0")/../.."
preset=paper steps=3 harness="" python=python3
while [ $# -gt 0 ]; do
  case "$1" in
    --preset) preset="$2"; shift 2 ;;
    --steps) steps="$2"; shift 2 ;;
    --harness) harness="$2"; shift 2 ;;
    --python) python="$2"; shift 2 ;;
    *) echo "unknown argument $1; usage: $0 [--preset paper] [--steps 3] [--harness BIN] [--python PY]" >&2; exit 2 ;;
  esac
done
XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-$(mktemp -d)}"
export XDG_RUNTIME_DIR
if [ -z "$harness" ]; then
  # The project's dev profile: optimised like release, with line tables only, so it builds faster.
  t0=$SECONDS
  cargo build -p harness --features gpu >&2 || { echo '{"build": "failed"}'; exit 1; }
  echo "{\"build\": \"cargo build -p harness --features gpu\", \"seconds\": $((SECONDS - t0))}"
  harness="${CARGO_TARGET_DIR:-target}/debug/harness"
fi
if command -v vulkaninfo > /dev/null; then
  vulkaninfo --summary 2>&1 | grep -v XDG_RUNTIME_DIR >&2
else
  echo "vulkaninfo: not installed (Debian: vulkan-tools); the adapter burn picks is its default" >&2
fi
# Peak GPU memory of one command: nvidia-smi sampled in the background, the maximum of its samples
# above the idle level, in MiB; null without nvidia-smi.
gpu_peak() {
  local idle log pid rc
  if ! command -v nvidia-smi > /dev/null; then
    echo null > "$tmp/peak"; "$@"; return
  fi
  idle=$(nvidia-smi --query-gpu=memory.used --format=csv,noheader,nounits | head -1)
  log="$tmp/smi"
  nvidia-smi --query-gpu=memory.used --format=csv,noheader,nounits -lms 100 > "$log" &
  pid=$!
  "$@"; rc=$?
  kill "$pid" 2> /dev/null; wait "$pid" 2> /dev/null
  sort -n "$log" | tail -1 | awk -v idle="$idle" '{print $1 - idle}' > "$tmp/peak"
  return $rc
}
tmp=$(mktemp -d)
failed=0
for m in individual joint dlc; do
  if gpu_peak "$harness" bench-train --method "$m" --preset "$preset" --device wgpu --steps "$steps" --json \
      > "$tmp/burn.json" 2> "$tmp/burn.log"; then
    "$python" -c 'import json,sys; d=json.load(open(sys.argv[1])); print(json.dumps(dict(impl="burn-wgpu", method=d["method"], preset=d["preset"], train_step_s=d["train_step_s"], train_step_min_s=d["train_step_min_s"], steps=d["train_steps_timed"], final_model_loss=d["final_model_loss"], gpu_peak_mib=json.loads(open(sys.argv[2]).read()), host_peak_rss_mib=d["peak_rss_mb"])))' \
      "$tmp/burn.json" "$tmp/peak"
  else
    echo "{\"impl\": \"burn-wgpu\", \"method\": \"$m\", \"error\": \"bench-train failed\"}"; tail -5 "$tmp/burn.log" >&2; failed=1
  fi
  if gpu_peak "$python" scripts/reference/torch_train_step.py --method "$m" --preset "$preset" --device cuda --steps "$steps" \
      > "$tmp/torch.out" 2> "$tmp/torch.log"; then
    tail -1 "$tmp/torch.out"
  else
    echo "{\"impl\": \"pytorch\", \"method\": \"$m\", \"error\": $("$python" -c 'import json,sys; print(json.dumps((open(sys.argv[1]).read().strip().splitlines()[-1:] or ["no output"])[0]))' "$tmp/torch.log")}"
    failed=1
  fi
done
rm -rf "$tmp"
exit "$failed"
