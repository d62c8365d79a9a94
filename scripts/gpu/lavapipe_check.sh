#!/usr/bin/env bash
# The wgpu path checked without a GPU (docs/dlc.md#devices), on Mesa's software Vulkan driver
# (lavapipe, Debian's mesa-vulkan-drivers). For each method:
#   1. `harness train --device wgpu --preset smoke` completes and config.json records the device;
#   2. the model loss after `bench-train`'s two train steps on wgpu agrees with the same two steps on
#      the CPU with the same kernels (fused_gru and gemm_convs off, as on wgpu) within a relative
#      --tol (default 1e-4: the two backends sum in other orders, ~1e-7 relative per f32 sum, and
#      two Adam steps do not grow that to 1e-4; a wrong op gives percent-size differences);
#   3. its checkpoint loads on the CPU and races (`harness race`, 200 steps, against `random`).
# Prints one JSON line per method and exits 1 if any check fails.
#
#   scripts/gpu/lavapipe_check.sh --harness BIN --out DIR [--tol 1e-4]
#
# BIN is a harness built with `--features gpu`.
set -euo pipefail
harness="" out="" tol="1e-4"
while [ $# -gt 0 ]; do
  case "$1" in
    --harness) harness="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --tol) tol="$2"; shift 2 ;;
    *) echo "unknown argument $1; usage: $0 --harness BIN --out DIR [--tol 1e-4]" >&2; exit 2 ;;
  esac
done
[ -x "$harness" ] || { echo "--harness: $harness is not an executable (build it with cargo build -p harness --features gpu)" >&2; exit 2; }
[ -n "$out" ] || { echo "--out DIR is required" >&2; exit 2; }
icd=/usr/share/vulkan/icd.d/lvp_icd.x86_64.json
[ -f "$icd" ] || { echo "no lavapipe ICD at $icd: install Debian's mesa-vulkan-drivers" >&2; exit 2; }
# lavapipe only, whatever else the machine offers; a private runtime dir quiets the loader's
# "XDG_RUNTIME_DIR is invalid" lines.
export VK_ICD_FILENAMES="$icd"
XDG_RUNTIME_DIR="$(mktemp -d)"
export XDG_RUNTIME_DIR
rm -rf "$out"
mkdir -p "$out"
failed=0
for m in individual joint dlc; do
  t0=$(date +%s.%N)
  "$harness" train --method "$m" --preset smoke --device wgpu --log --out "$out/$m" > "$out/$m.train.log" 2>&1 \
    || { echo "{\"method\": \"$m\", \"ok\": false, \"error\": \"train --device wgpu failed; see $out/$m.train.log\"}"; tail -5 "$out/$m.train.log" >&2; failed=1; continue; }
  t1=$(date +%s.%N)
  recorded=$(grep -c '"device": "wgpu"' "$out/$m/config.json" || true)
  w=$("$harness" bench-train --method "$m" --preset smoke --device wgpu --steps 1 --json 2> "$out/$m.bench-wgpu.log")
  c=$("$harness" bench-train --method "$m" --preset smoke --set fused_gru=false --set gemm_convs=false --steps 1 --json 2> "$out/$m.bench-cpu.log")
  race=$("$harness" race --agents "checkpoint:$out/$m,random" --track-seed 0 --max-steps 200 --json 2> "$out/$m.race.log") \
    || race=""
  python3 - "$m" "$w" "$c" "$race" "$tol" "$recorded" "$t0" "$t1" <<'PY' || failed=1
import json, sys
m, w, c, race, tol, recorded, t0, t1 = sys.argv[1:]
train_s = float(t1) - float(t0)
w, c = json.loads(w), json.loads(c)
lw, lc = w["final_model_loss"], c["final_model_loss"]
rel = abs(lw - lc) / abs(lc)
acts = bool(race) and json.loads(race)["steps"] > 0
ok = rel <= float(tol) and acts and recorded == "1" and w["device"] == "wgpu"
print(json.dumps(dict(method=m, ok=ok, train_s=round(train_s, 1), config_records_wgpu=recorded == "1",
                      wgpu_model_loss=lw, cpu_model_loss=lc, rel_diff=rel, tol=float(tol),
                      wgpu_train_step_s=w["train_step_s"], cpu_train_step_s=c["train_step_s"],
                      checkpoint_races_on_cpu=acts)), flush=True)
sys.exit(0 if ok else 1)
PY
done
exit "$failed"
