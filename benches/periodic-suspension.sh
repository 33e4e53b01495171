#!/usr/bin/env bash
# Hindered settling of a homogeneous suspension (openfoam-case/periodic-suspension) at solid
# fractions 0.05 ... 0.3 on the wc back-end (or OpenFOAM), reported against Richardson-Zaki
# (VALIDATION.md, "Periodic suspension"). No tolerance: the correlation is for settling in a
# container, the periodic box has no walls and a suspension of finite size.
#   benches/periodic-suspension.sh [--fluid wc|openfoam] [out-dir]
set -euo pipefail
cd "$(dirname "$0")/.."
fluid=wc
if [ "${1:-}" = "--fluid" ]; then
  fluid=${2:?--fluid needs wc or openfoam}
  shift 2
fi
out=${1:-target/periodic-suspension-$fluid}
mkdir -p "$out"
target=${CARGO_TARGET_DIR:-target}
cargo build --release --quiet
if [ "$fluid" = openfoam ]; then
  adapters/openfoam/build.sh >/dev/null
fi
case=openfoam-case/periodic-suspension
# 1 mm spheres in a 10 mm cube: N = φ V / V_p = 1909.9 φ.
for n in 95 191 382 573; do
  "$target/release/cfddem" run "$case" --quiet --no-vtk --fluid "$fluid" --out "$out/n$n" \
    --set "particles.fill.0.species.0.count=$n" >/dev/null
done
python3 - "$out" <<'PY'
import csv, math, sys
out = sys.argv[1]
d, rho_p, rho_f, mu, g, L = 1e-3, 2500.0, 1000.0, 1e-3, 9.81, 0.01
vp = math.pi * d**3 / 6
# u_t by Schiller-Naumann (Re_t ~ 146 for these spheres), bisection on the force balance.
def drag(u):
    re = rho_f * u * d / mu
    return 3 * math.pi * mu * d * u * (1 + 0.15 * re**0.687)
lo, hi = 0.0, 1.0
for _ in range(200):
    mid = 0.5 * (lo + hi)
    lo, hi = (mid, hi) if drag(mid) < (rho_p - rho_f) * vp * g else (lo, mid)
ut = 0.5 * (lo + hi)
re_t = rho_f * ut * d / mu
n_rz = 4.45 * re_t ** -0.1
print(f"{out}: u_t (Schiller-Naumann) {ut:.4f} m/s, Re_t {re_t:.0f}, Richardson-Zaki n = {n_rz:.2f} (unbounded)")
print("phi    slip (m/s)  RZ u_t eps^(n-1)  ratio")
for n in (95, 191, 382, 573):
    run = f"{out}/n{n}"
    rows = list(csv.DictReader(open(f"{run}/series.csv")))
    half = rows[len(rows) // 2:]
    v = sum(float(r["vz_mean_glass"]) for r in half) / len(half)
    phi = n * vp / L**3
    eps = 1 - phi
    # The liquid's mean velocity from the zero total momentum of both phases (the imposed
    # gradient carries the mixture's weight): eps rho_f u + phi rho_p v = 0.
    u = -phi * rho_p * v / (eps * rho_f)
    slip = u - v
    rz = ut * eps ** (n_rz - 1)
    print(f"{phi:.3f}  {slip:.4f}      {rz:.4f}            {slip / rz:.3f}")
PY
