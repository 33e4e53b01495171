#!/usr/bin/env bash
# The small bed cases on the wc back-end once per drag law (VALIDATION.md, "Every drag law on
# the beds"): ergun-small's fixed bed against Ergun and its plateau, fluidised-bed-small's
# expansion against the law's own homogeneous bed and against Richardson-Zaki, and the plateau.
# No tolerance here: the tests hold the shipped laws (rong, di_felice) to theirs.
#   benches/drag-laws.sh [out-dir] [law ...]
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-target/drag-laws}
shift || true
laws=("$@")
[ ${#laws[@]} -gt 0 ] || laws=(di_felice schiller_naumann gidaspow wen_yu beetstra koch_hill rong)
mkdir -p "$out"
cargo build --release --quiet
for law in "${laws[@]}"; do
  for case in ergun-small fluidised-bed-small; do
    dir="$out/$case-$law"
    [ -f "$dir/bed_evaluation.json" ] && [ -f "$dir/summary.json" ] && continue
    ./target/release/cfddem run "openfoam-case/$case" --quiet --no-vtk --out "$dir" \
      --set "fluid.coupling.drag=\"$law\"" >/dev/null
  done
done
python3 - "$out" "${laws[@]}" <<'PY'
import json, sys
out, laws = sys.argv[1], sys.argv[2:]
print("| drag law | ergun-small fixed bed vs Ergun (3 steps) | plateau vs weight | U_mf measured / Ergun | fluidised-bed-small ε vs Richardson-Zaki (30, 60 mm/s) | ΔP vs weight (30, 60 mm/s) | wall s (both) |")
print("|---|---|---:|---:|---|---|---:|")
for law in laws:
    e = json.load(open(f"{out}/ergun-small-{law}/bed_evaluation.json"))
    f = json.load(open(f"{out}/fluidised-bed-small-{law}/bed_evaluation.json"))
    wall = sum(json.load(open(f"{out}/{c}-{law}/summary.json"))["wall_seconds"] for c in ("ergun-small", "fluidised-bed-small"))
    ev = e.get("evaluation")
    fixed = ", ".join(f"{100 * p['deviation']:+.1f} %" for p in ev["fixed_bed"]) if ev else "–"
    plateau = f"{100 * ev['plateau_deviation']:+.1f} %" if ev else "–"
    umf = f"{ev['umf_measured'] * 1e3:.1f} / {ev['umf_ergun'] * 1e3:.1f} mm/s" if ev else "–"
    x = f.get("expansion")
    eps = ", ".join(f"{p['bed_void_fraction']:.3f} ({100 * p['void_fraction_deviation']:+.1f} %)" for p in x["points"]) if x else "–"
    dp = ", ".join(f"{100 * p['pressure_deviation']:+.1f} %" for p in x["points"]) if x else "–"
    print(f"| `{law}` | {fixed} | {plateau} | {umf} | {eps} | {dp} | {wall:.0f} |")
PY
