#!/usr/bin/env bash
# Same bits: the 10,000 dem-bed after 500 steps from one settled state, run by this checkout's
# cfddem and by another commit's, at every SIMD level this CPU runs and at 1 and 2 threads.
# Prints the md5 of each final state (positions, velocities, spins as raw f64 bits); exits 1
# unless all of them, HEAD's and the base's, are one value. A base older than 8abd23a (the
# particles first put in spatial order) sums each particle's contacts in another order, so its
# bits differ by round-off: compare against a later one.
#
#   benches/bits.sh BASE_COMMIT [PARTICLES] [STEPS]
#
# Shares target/pairs with benches/pairs.sh (the base's worktree and the settled bed).
set -euo pipefail
cd "$(dirname "$0")/.."
base=${1:?usage: benches/bits.sh BASE_COMMIT [PARTICLES] [STEPS]}
n=${2:-10000}
steps=${3:-500}

. benches/base-build.sh
build_base "$base"
snapshot="$work/settled-$n.bin"
[ -f "$snapshot" ] || CFDDEM_DEM_SNAPSHOT="$snapshot" target/release/cfddem bench dem \
  --particles "$n" --steps 1 --repeat 1 >/dev/null 2>&1

levels=(baseline)
grep -qw avx2 /proc/cpuinfo && levels+=(avx2)
grep -qw avx512f /proc/cpuinfo && levels+=(avx512)
sums=()
for who in HEAD base; do
  bin=target/release/cfddem label="HEAD $(git rev-parse --short HEAD)"
  [ "$who" = base ] && bin="$base_bin" label="base ${rev:0:7}"
  for level in "${levels[@]}"; do
    for threads in 1 2; do
      out="$work/final-$who-$level-$threads.bin"
      CFDDEM_DEM_SIMD=$level CFDDEM_DEM_SNAPSHOT="$snapshot" CFDDEM_DEM_SNAPSHOT_OUT="$out" \
        "$bin" bench dem --particles "$n" --threads "$threads" --steps "$steps" --repeat 1 >/dev/null 2>&1
      sum=$(md5sum "$out" | cut -c1-12)
      sums+=("$sum")
      echo "$label $level, $threads thread(s): $sum"
    done
  done
done
if [ "$(printf '%s\n' "${sums[@]}" | sort -u | wc -l)" -eq 1 ]; then
  echo "same bits: ${sums[0]} everywhere"
else
  echo "the bits differ" >&2
  exit 1
fi
