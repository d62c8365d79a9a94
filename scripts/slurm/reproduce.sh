#!/usr/bin/env bash
# Runs `harness reproduce` on a Slurm cluster: one array job of training units, one array job of
# evaluation units (tournaments and single-agent runs) that starts when training succeeded, then the
# report. Every unit resumes after preemption (--requeue), so a requeued task loses no finished race.
#
#   scripts/slurm/reproduce.sh --preset quick --out results/runs/quick [--seed 0] [--wait]
#                              [--partition P] [--cpus 2] [--harness PATH]
#                              [--mem-train SIZE] [--mem-eval SIZE]
#
# Memory per task (sbatch --mem), by preset unless given. `paper` training: a `dlc` train step peaks
# at 19.5 GiB (measured, `harness bench-train --method dlc --preset paper`) and the replay of 200
# races holds 11 GB of 96×96 frames (200 races × 1001 steps × 2 cars × 27,648 bytes), so 40G; its
# evaluations only race (8G). `quick` and `smoke` need well under 2 GB.
set -euo pipefail
preset=smoke; out=; seed=0; wait=; partition=; cpus=2; mem_train=; mem_eval=
harness=${HARNESS:-target/release/harness}
while [ $# -gt 0 ]; do
  case "$1" in
    --preset) preset=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --seed) seed=$2; shift 2 ;;
    --wait) wait=--wait; shift ;;
    --partition) partition="--partition=$2"; shift 2 ;;
    --cpus) cpus=$2; shift 2 ;;
    --harness) harness=$2; shift 2 ;;
    --mem-train) mem_train=$2; shift 2 ;;
    --mem-eval) mem_eval=$2; shift 2 ;;
    *) echo "unknown argument $1 (see the header of $0)" >&2; exit 2 ;;
  esac
done
[ -n "$out" ] || { echo "--out DIR is required" >&2; exit 2; }
case "$preset" in
  paper) : "${mem_train:=40G}" "${mem_eval:=8G}" ;;
  *) : "${mem_train:=2G}" "${mem_eval:=2G}" ;;
esac
[ -x "$harness" ] || { echo "$harness not found: cargo build --release -p harness first (or --harness PATH)" >&2; exit 2; }
command -v sbatch >/dev/null || { echo "sbatch not found: run on a Slurm cluster (or scripts/slurm/local-cluster.sh)" >&2; exit 2; }
harness=$(realpath "$harness")
mkdir -p "$out/slurm"
out=$(realpath "$out")
"$harness" reproduce --preset "$preset" --seed "$seed" --out "$out" --plan > "$out/slurm/plan.txt"
for p in 0 1; do awk -v p=$p '$1 == p {print $2}' "$out/slurm/plan.txt" > "$out/slurm/phase$p.txt"; done
n0=$(wc -l < "$out/slurm/phase0.txt"); n1=$(wc -l < "$out/slurm/phase1.txt")
task() { # the sbatch body of phase $1
  cat <<BODY
#!/usr/bin/env bash
set -euo pipefail
unit=\$(sed -n "\$((SLURM_ARRAY_TASK_ID + 1))p" "$out/slurm/phase$1.txt")
exec "$harness" reproduce --preset "$preset" --seed "$seed" --out "$out" --unit "\$unit" --log
BODY
}
common=(--parsable --requeue --cpus-per-task="$cpus" --output="$out/slurm/%x-%A_%a.log" $partition)
train=$(task 0 | sbatch "${common[@]}" --mem="$mem_train" --job-name=mcr-train --array=0-$((n0 - 1)))
evals=$(task 1 | sbatch "${common[@]}" --mem="$mem_eval" --job-name=mcr-eval --array=0-$((n1 - 1)) --dependency=afterok:"$train")
report=$(sbatch --parsable --output="$out/slurm/report-%j.log" --job-name=mcr-report --dependency=afterok:"$evals" $partition $wait \
  --wrap "\"$harness\" reproduce --preset \"$preset\" --seed $seed --out \"$out\" --unit report --log")
echo "submitted: train $train ($n0 tasks), evaluations $evals ($n1 tasks), report $report"
