#!/usr/bin/env bash
# The Ten Cate E1–E4 table of VALIDATION.md: each case with each drag law on a fluid back-end
# (default wc), printed as a Markdown table. Not part of the test command (16 runs, ~3 min on
# 2 cores); tests/suite/ten_cate.rs checks the default law.
#   tests/scripts/ten-cate-table.sh [wc|openfoam]
set -euo pipefail
cd "$(dirname "$0")/../.."
fluid=${1:-wc}
cargo build --release --quiet
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
echo "| case | u∞ experiment | drag law | cfddem ($fluid) | error vs u∞ | law alone, unbounded | cfddem vs law alone | max Mach | wall s |"
echo "|---|---|---|---|---|---|---|---|---|"
for e in 1 2 3 4; do
  for law in di_felice schiller_naumann gidaspow beetstra; do
    ./target/release/cfddem run "openfoam-case/sedimentation-E$e" --fluid "$fluid" --drag "$law" \
      --no-vtk --quiet --out "$out/E$e-$law" >/dev/null
    python3 - "$out/E$e-$law/summary.json" "E$e" "$law" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
u, x, l = s["terminal_velocity"], s["experiment_terminal_velocity"], s["drag_law_terminal_velocity"]
mach = s.get("max_mach")
print(f"| {sys.argv[2]} | {x} | {sys.argv[3]} | {u:.4f} | {100*(u/x-1):+.1f} % | {l:.4f} | {100*(u/l-1):+.1f} % | "
      f"{'%.1e' % mach if mach is not None else '—'} | {s['wall_seconds']:.1f} |")
PY
  done
done
