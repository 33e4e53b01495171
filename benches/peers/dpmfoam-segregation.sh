#!/usr/bin/env bash
# DPMFoam peer benchmark: OpenFOAM's own CFD-DEM on the segregation set-up of docs/cases.md
# (the case beside this script, dpmfoam-segregation/: 10,000 spheres, 8 x 8 x 24 cells,
# 100 steps of 1e-4 s).
#
# usage: dpmfoam-segregation.sh NP [WORKDIR]
#   Copies the case into WORKDIR (default <repo>/target/peers/dpmfoam), generates the particle
#   positions (fixed seed), meshes, runs DPMFoam serially (NP=1) or with decomposePar + mpirun,
#   and prints as last line:
#   DPMFOAM ranks=<NP> steps=<n> seconds_per_step=<s> seconds_per_simulated_second=<s/1e-4>
#   (seconds per step from the ExecutionTime of steps 2..100: step 1 holds start-up and injection).
set -euo pipefail
die() { echo "dpmfoam-segregation: ERROR: $*" >&2; exit 1; }
log() { echo "dpmfoam-segregation: $*" >&2; }
np=${1:?usage: dpmfoam-segregation.sh NP [WORKDIR]}
repo=$(cd "$(dirname "$0")/../.." && pwd)
src=$repo/benches/peers/dpmfoam-segregation
[ -d "$src" ] || die "no DPMFoam case at $src"
work=${2:-$repo/target/peers/dpmfoam}/np$np
if ! command -v DPMFoam >/dev/null 2>&1; then
  log "installing OpenFOAM (adapters/openfoam/install.sh)"
  "$repo/adapters/openfoam/install.sh" >&2
fi
export WM_PROJECT_DIR=/usr/share/openfoam
rm -rf "$work" && mkdir -p "$work" && cp -r "$src"/. "$work"/
cd "$work"
python3 gen_positions.py >log.gen_positions 2>&1 || die "gen_positions.py failed (log.gen_positions)"
blockMesh >log.blockMesh 2>&1 || die "blockMesh failed (log.blockMesh)"
if [ "$np" -gt 1 ]; then
  sed -i "s/^numberOfSubdomains.*/numberOfSubdomains $np;/" system/decomposeParDict
  decomposePar -force >log.decomposePar 2>&1 || die "decomposePar failed"
  log "running DPMFoam on $np ranks"
  mpirun --allow-run-as-root -np "$np" -x WM_PROJECT_DIR DPMFoam -parallel >log.DPMFoam 2>&1 || die "DPMFoam failed (log.DPMFoam)"
else
  log "running DPMFoam serially"
  DPMFoam >log.DPMFoam 2>&1 || die "DPMFoam failed (log.DPMFoam)"
fi
python3 - "$np" <<'PY'
import re, sys
t = [float(m.group(1)) for m in re.finditer(r"ExecutionTime = ([0-9.eE+-]+) s", open("log.DPMFoam").read())]
if len(t) < 3:
    sys.exit("dpmfoam-segregation: ERROR: too few ExecutionTime lines in log.DPMFoam")
steps = len(t) - 1
per_step = (t[-1] - t[0]) / steps
print(f"DPMFOAM ranks={sys.argv[1]} steps={steps} seconds_per_step={per_step:.6g} seconds_per_simulated_second={per_step / 1e-4:.6g}")
PY
