#!/usr/bin/env bash
# The process-tree campaign: `harness race` against an external agent that forks a worker and a
# grandchild (the grandchild in its own session), started in three command shapes (direct, a
# forking wrapper, `cd DIR && ...`); each trial kills the harness mid-race with SIGKILL, SIGTERM
# or SIGINT after a random delay and checks that no agent process is alive 2 s later.
# Run by hand (not by CI; `baselines/tests/containment.rs` is CI's):
#   scripts/chaos/kill_agent_tree.sh [--trials N] [--harness PATH]
set -euo pipefail
trials=18
harness=target/debug/harness
while [ $# -gt 0 ]; do
  case "$1" in
    --trials) trials="$2"; shift 2 ;;
    --harness) harness="$2"; shift 2 ;;
    *) echo "usage: $0 [--trials N] [--harness PATH]" >&2; exit 2 ;;
  esac
done
[ -x "$harness" ] || { echo "no harness at $harness (cargo build -p harness, or --harness PATH)" >&2; exit 2; }
case "$trials" in ''|*[!0-9]*) echo "--trials must be a non-negative integer, got $trials" >&2; exit 2 ;; esac
dir=$(mktemp -d /tmp/mcr-tree.XXXXXX)
cat > "$dir/agent.sh" <<'EOF'
#!/bin/sh
echo $$ >> "$PIDS"
sh -c 'echo $$ >> "$PIDS"; setsid sh -c "echo \$\$ >> \"\$PIDS\"; exec sleep 1000" & exec sleep 1000' &
while [ "$(wc -l < "$PIDS")" -lt 3 ]; do sleep 0.02; done
printf '{"name": "tree", "uses_pixels": false, "uses_state": false}\n'
while read -r line; do
  case "$line" in *'"act"'*) sleep 0.01; printf '{"steer": 0, "gas": 0.2, "brake": 0}\n';; esac
done
EOF
printf '#!/bin/sh\nsh "$(dirname "$0")/agent.sh"\necho wrapper done >&2\n' > "$dir/wrapper.sh"

alive() { [ -r "/proc/$1/stat" ] && ! awk '{sub(/.*\) /, ""); exit !($1 == "Z" || $1 == "X")}' "/proc/$1/stat"; }
shapes=("sh $dir/agent.sh" "sh $dir/wrapper.sh" "cd $dir && sh agent.sh")
signals=(KILL TERM INT)
leaks=0
for ((t = 0; t < trials; t++)); do
  shape=${shapes[$((t % 3))]}
  sig=${signals[$(((t / 3) % 3))]}
  export PIDS="$dir/pids-$t"
  : > "$PIDS"
  # A script's background job starts with SIGINT ignored (POSIX): without the reset, the SIGINT
  # trials would be normal exits.
  env --default-signal=INT "$harness" race --track-seed "$t" --agents "external:$shape,racer" \
    --max-steps 1000 >/dev/null 2>&1 &
  h=$!
  sleep "0.$((RANDOM % 9 + 1))"
  while [ "$(wc -l < "$PIDS")" -lt 3 ]; do sleep 0.05; done
  sleep "0.$((RANDOM % 9 + 1))"
  kill -s "$sig" "$h" 2>/dev/null || true
  wait "$h" 2>/dev/null || true
  sleep 2
  left=()
  for p in $(cat "$PIDS"); do alive "$p" && left+=("$p"); done
  if [ ${#left[@]} -gt 0 ]; then
    echo "trial $t ($shape, SIG$sig): left ${left[*]}" >&2
    kill -9 "${left[@]}" 2>/dev/null || true
    leaks=$((leaks + 1))
  fi
done
rm -rf "$dir"
echo "{\"trials\": $trials, \"leaks\": $leaks}"
[ "$leaks" -eq 0 ]
