#!/usr/bin/env bash
# Same results for the shipped cases: every case in openfoam-case/ run for a short time by this
# checkout's cfddem and by another commit's, on the built-in solver (or DEM only), and compared:
# each line of the base's series.csv must be the start of HEAD's line (new columns may only be
# appended), and every other CSV (the figures' data) and summary value the base has must be the
# same. Exits 1 on the first difference.
#
#   benches/series-bits.sh BASE_COMMIT [END_SECONDS] [THREADS]
#
# END_SECONDS (default 0.1) replaces each case's [time] end, a shortened run of the same case.
# Shares target/pairs with benches/pairs.sh (the base's worktree).
set -euo pipefail
cd "$(dirname "$0")/.."
base=${1:?usage: benches/series-bits.sh BASE_COMMIT [END_SECONDS] [THREADS]}
end=${2:-0.1}
threads=${3:-2}

. benches/base-build.sh
build_base "$base"
root="$work/series"
rm -rf "$root"
status=0
for case_dir in openfoam-case/*/; do
  name=$(basename "$case_dir")
  [ -f "$case_dir/case.toml" ] || continue
  for who in head base; do
    bin=target/release/cfddem
    [ "$who" = base ] && bin="$base_bin"
    dir="$root/$who/$name"
    mkdir -p "$dir"
    cp -r "$case_dir"/. "$dir/case"
    # The first `end =` after [time] is the run's end.
    awk -v end="$end" '/^\[/{in_time=($0=="[time]")} in_time && /^end *=/ && !done {print "end = " end; done=1; next} {print}' \
      "$case_dir/case.toml" >"$dir/case/case.toml"
    if [ "$name" != dem-bed ] && grep -q '^backend = "openfoam"' "$dir/case/case.toml"; then
      sed -i 's/^backend = "openfoam"/backend = "wc"/' "$dir/case/case.toml"
    fi
    "$bin" run "$dir/case" --out "$dir/out" --threads "$threads" --no-vtk -q >"$dir/log" 2>&1 ||
      { echo "$name: the $who run failed, see $dir/log" >&2; exit 1; }
  done
  b="$root/base/$name/out" h="$root/head/$name/out"
  if ! python3 - "$b" "$h" <<'EOF'; then
import json, os, sys
base, head = sys.argv[1], sys.argv[2]
ok = True
for f in sorted(os.listdir(base)):
    bp, hp = os.path.join(base, f), os.path.join(head, f)
    if f == "series.csv":
        bl, hl = open(bp).read().splitlines(), open(hp).read().splitlines()
        if len(bl) != len(hl) or any(not h.startswith(b) or (len(h) > len(b) and h[len(b)] != ",") for b, h in zip(bl, hl)):
            print(f"  series.csv: an existing column differs"); ok = False
    elif f.endswith(".csv"):
        if not os.path.exists(hp) or open(bp, "rb").read() != open(hp, "rb").read():
            print(f"  {f} differs"); ok = False
    elif f == "summary.json":
        bs, hs = json.load(open(bp)), json.load(open(hp))
        timing = ("seconds", "wall", "per_second", "phase", "threads", "version", "date", "host", "checkpoint")
        for k, v in bs.items():
            if any(t in k for t in timing) or isinstance(v, dict):
                continue
            if k == "max_overlap_over_d" and "final_max_overlap_over_d" not in bs:
                # Was the final state's, is now the largest of the run: the final one moved.
                if hs.get("final_max_overlap_over_d") != v:
                    print(f"  summary {k}: {v} vs final_max_overlap_over_d {hs.get('final_max_overlap_over_d')}"); ok = False
            elif hs.get(k) != v:
                print(f"  summary {k}: {v} vs {hs.get(k)}"); ok = False
sys.exit(0 if ok else 1)
EOF
    echo "$name: DIFFERENT"; status=1
  else
    echo "$name: same ($(wc -l <"$b/series.csv") series lines; $(ls "$b" | grep -c '\.csv$') CSV files)"
  fi
done
exit $status
