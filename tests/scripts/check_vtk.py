#!/usr/bin/env python3
"""Checks the ParaView output of cfddem runs with meshio, independently of cfddem's own code.

Usage: check_vtk.py RUN_DIR [RUN_DIR ...] [--against REF_DIR] [tolerances]

For each run folder (holding particles.pvd and, for a coupled run, fluid.pvd):
  - every point and cell array of every frame is finite;
  - the void fraction is within (0, 1];
  - the particle count and the total particle mass are the same in every frame (relative 1e-12);
  - particle ids are 0..n-1 in every frame.
With --against REF_DIR, the fields of each run and of REF_DIR at the same output times agree:
  - RMS of the void-fraction difference <= --eps-rms (default 0.03);
  - RMS |u - u_ref| <= --u-rel (default 0.5) x RMS |u_ref| + 1e-6 m/s;
  - per material, the mean particle height differs by <= --z-rel (default 0.02) x the box height.
Prints one line per check and exits 1 if any fails.
"""
import argparse
import os
import re
import sys

import meshio
import numpy as np

failures = []


def check(ok, what):
    print(("ok    " if ok else "FAIL  ") + what)
    if not ok:
        failures.append(what)


def series(run_dir, stem):
    """(time, path) of the frames listed in RUN_DIR/STEM.pvd."""
    pvd = os.path.join(run_dir, stem + ".pvd")
    if not os.path.exists(pvd):
        return []
    text = open(pvd).read()
    frames = re.findall(r'timestep="([^"]+)"[^>]*file="([^"]+)"', text)
    return [(float(t), os.path.join(run_dir, f)) for t, f in frames]


def arrays(mesh):
    for name, data in mesh.point_data.items():
        yield "point", name, np.asarray(data)
    for name, blocks in mesh.cell_data.items():
        for data in blocks:
            yield "cell", name, np.asarray(data)


def check_run(run_dir):
    particles = series(run_dir, "particles")
    check(len(particles) > 0, f"{run_dir}: particles.pvd lists frames ({len(particles)})")
    if not particles:
        return
    counts, masses = [], []
    nonfinite = []
    bad_ids = []
    for t, path in particles:
        m = meshio.read(path)
        n = len(m.points)
        counts.append(n)
        masses.append(float(np.sum(m.point_data["mass"])))
        if not np.all(np.isfinite(m.points)):
            nonfinite.append(f"points at t={t}")
        for kind, name, data in arrays(m):
            if not np.all(np.isfinite(data)):
                nonfinite.append(f"{kind} {name} at t={t}")
        if not np.array_equal(np.sort(m.point_data["id"].ravel()), np.arange(n)):
            bad_ids.append(t)
    check(not nonfinite, f"{run_dir}: every particle array finite in {len(particles)} frames {nonfinite[:3]}")
    check(len(set(counts)) == 1, f"{run_dir}: particle count constant ({counts[0]} in frame 0, range {min(counts)}..{max(counts)})")
    spread = (max(masses) - min(masses)) / max(masses)
    check(spread <= 1e-12, f"{run_dir}: total particle mass constant ({masses[0]:.9e} kg, relative spread {spread:.1e} <= 1e-12)")
    check(not bad_ids, f"{run_dir}: particle ids 0..n-1 in every frame {bad_ids[:3]}")

    fluid = series(run_dir, "fluid")
    if not fluid:
        print(f"      {run_dir}: no fluid.pvd (DEM-only run)")
        return
    nonfinite, eps_lo, eps_hi = [], 1.0, 0.0
    for t, path in fluid:
        m = meshio.read(path)
        for kind, name, data in arrays(m):
            if not np.all(np.isfinite(data)):
                nonfinite.append(f"{kind} {name} at t={t}")
        eps = m.cell_data["void_fraction"][0]
        eps_lo, eps_hi = min(eps_lo, float(eps.min())), max(eps_hi, float(eps.max()))
    check(not nonfinite, f"{run_dir}: every fluid array finite in {len(fluid)} frames {nonfinite[:3]}")
    check(0.0 < eps_lo and eps_hi <= 1.0, f"{run_dir}: void fraction within (0, 1] (min {eps_lo:.4f}, max {eps_hi:.6f})")


def common(a, b, tol):
    return [(ta, fa, fb) for ta, fa in a for tb, fb in b if abs(ta - tb) <= tol]


def compare(run_dir, ref_dir, args):
    fa, fb = series(run_dir, "fluid"), series(ref_dir, "fluid")
    pairs = common(fa, fb, 1e-6)
    check(len(pairs) > 0, f"{run_dir} vs {ref_dir}: fluid frames at common times ({len(pairs)})")
    worst_eps, worst_u = 0.0, 0.0
    for t, a, b in pairs:
        ma, mb = meshio.read(a), meshio.read(b)
        ea, eb = ma.cell_data["void_fraction"][0], mb.cell_data["void_fraction"][0]
        ua, ub = ma.cell_data["velocity"][0], mb.cell_data["velocity"][0]
        if ea.shape != eb.shape:
            check(False, f"same fluid cells at t={t}: {ea.shape} vs {eb.shape}")
            return
        eps_rms = float(np.sqrt(np.mean((ea - eb) ** 2)))
        u_rms = float(np.sqrt(np.mean(np.sum((ua - ub) ** 2, axis=1))))
        u_ref = float(np.sqrt(np.mean(np.sum(ub**2, axis=1))))
        worst_eps = max(worst_eps, eps_rms)
        worst_u = max(worst_u, u_rms / (args.u_rel * u_ref + 1e-6))
    check(worst_eps <= args.eps_rms, f"{run_dir} vs {ref_dir}: RMS Δε at every common time {worst_eps:.3e} <= {args.eps_rms}")
    check(worst_u <= 1.0, f"{run_dir} vs {ref_dir}: RMS |Δu| <= {args.u_rel} RMS |u_ref| + 1e-6 m/s at every common time (worst {worst_u:.2f} of the bound)")

    pa, pb = series(run_dir, "particles"), series(ref_dir, "particles")
    worst_z, height = 0.0, None
    for t, a, b in common(pa, pb, 1e-6):
        ma, mb = meshio.read(a), meshio.read(b)
        if height is None:
            height = float(np.ptp(mb.points[:, 2])) or 1.0
        for mat in np.unique(mb.point_data["material"]):
            za = ma.points[ma.point_data["material"].ravel() == mat, 2].mean()
            zb = mb.points[mb.point_data["material"].ravel() == mat, 2].mean()
            worst_z = max(worst_z, abs(za - zb) / height)
    check(worst_z <= args.z_rel, f"{run_dir} vs {ref_dir}: mean particle height per material within {args.z_rel} of the bed height (worst {worst_z:.4f})")


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("runs", nargs="+")
    p.add_argument("--against")
    p.add_argument("--eps-rms", type=float, default=0.03)
    p.add_argument("--u-rel", type=float, default=0.5)
    p.add_argument("--z-rel", type=float, default=0.02)
    args = p.parse_args()
    for r in args.runs + ([args.against] if args.against else []):
        check_run(r)
    if args.against:
        for r in args.runs:
            compare(r, args.against, args)
    print(f"{len(failures)} check(s) failed" if failures else "all checks passed")
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
