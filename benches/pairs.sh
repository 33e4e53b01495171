#!/usr/bin/env bash
# Same-time pairs: the dem-bed timed with this checkout's cfddem and with another commit's, so
# host drift falls on both alike. When both fit on the cores at once (2 × THREADS ≤ cores) the
# two run at the same time, each pinned to its own cores (swapped every round); otherwise they
# run back to back, the order swapped every round. Each round starts both from the same settled
# bed and prints cfddem(HEAD)/cfddem(BASE) in particle-steps per second; the last line is the
# geometric mean and the spread (min, max) of the rounds.
#
#   benches/pairs.sh BASE_COMMIT [PARTICLES] [THREADS] [ROUNDS] [STEPS]
#   e.g. benches/pairs.sh 3308225 100000 2 8 1000
#
# The base is built in target/pairs/<commit> (a git worktree, its own target directory); the
# settled bed is computed once by HEAD's cfddem and kept in target/pairs/settled-<N>.bin.
set -euo pipefail
cd "$(dirname "$0")/.."
base=${1:?usage: benches/pairs.sh BASE_COMMIT [PARTICLES] [THREADS] [ROUNDS] [STEPS]}
n=${2:-10000}
threads=${3:-1}
rounds=${4:-6}
default_steps=2000
[ "$n" -ge 100000 ] && default_steps=500
steps=${5:-$default_steps}

. benches/base-build.sh
build_base "$base"
head_bin=target/release/cfddem
snapshot="$work/settled-$n.bin"

rate() { # binary [cpu list] → particle-steps/s of one timed block from the settled bed
  local pin=()
  [ -n "${2:-}" ] && pin=(taskset -c "$2")
  CFDDEM_DEM_SNAPSHOT="$snapshot" "${pin[@]}" "$1" bench dem --particles "$n" --threads "$threads" \
    --steps "$steps" --repeat 1 2>/dev/null |
    sed -n 's/^cfddem .*particle_steps_per_second=\([^ ]*\).*/\1/p'
}
[ -f "$snapshot" ] || rate "$head_bin" >/dev/null

cores=$(nproc)
together=$((2 * threads <= cores))
mode="back to back, order swapped every round"
[ "$together" -eq 1 ] && mode="at the same time on cores 0-$((threads - 1)) and $threads-$((2 * threads - 1)), swapped every round"
echo "pairs: $n particles, $threads thread(s), $steps steps per block, HEAD $(git rev-parse --short HEAD) vs ${rev:0:7}, $mode"
ratios=()
for r in $(seq 1 "$rounds"); do
  if [ "$together" -eq 1 ]; then
    lo="0-$((threads - 1))"; hi="$threads-$((2 * threads - 1))"
    [ $((r % 2)) -eq 0 ] && { t=$lo; lo=$hi; hi=$t; }
    rate "$head_bin" "$lo" > "$work/head.rate" &
    rate "$base_bin" "$hi" > "$work/base.rate" &
    wait
    h=$(cat "$work/head.rate"); b=$(cat "$work/base.rate")
  elif [ $((r % 2)) -eq 1 ]; then
    h=$(rate "$head_bin"); b=$(rate "$base_bin")
  else
    b=$(rate "$base_bin"); h=$(rate "$head_bin")
  fi
  ratio=$(python3 -c "print(f'{$h / $b:.4f}')")
  ratios+=("$ratio")
  echo "round $r: HEAD $h  base $b  ratio $ratio"
done
python3 - "${ratios[@]}" <<'EOF'
import math, sys
r = [float(x) for x in sys.argv[1:]]
gm = math.exp(sum(map(math.log, r)) / len(r))
print(f"geometric mean {gm:.4f} over {len(r)} pairs (min {min(r):.4f}, max {max(r):.4f})")
EOF
