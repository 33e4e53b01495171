#!/usr/bin/env python3
"""Particle centres for the DPMFoam peer case (docs/cases.md, segregation set-up).

Random sequential addition in the 20 x 20 x 60 mm box: candidate centres are drawn uniformly
(x, y, z in that order, from one seeded generator) at least 1.01 radii from every wall and kept
when no kept centre is closer than 1.01 d, so no two spheres touch at t = 0. A hash grid of
1.01 d cells makes each test look at 27 cells. Writes constant/kinematicCloudPositions.
"""
import math
import random
import sys

COUNT = 10_000
DIAMETER = 1.0e-3
SEPARATION = 1.01  # smallest centre distance, in diameters (and wall margin, in radii)
BOX = ((-10e-3, 10e-3), (-10e-3, 10e-3), (0.0, 60e-3))
SEED = 12345


def place(count, diameter, box, seed):
    rng = random.Random(seed)
    margin = SEPARATION * diameter / 2
    spacing = SEPARATION * diameter
    min_dist2 = spacing * spacing
    grid = {}
    centres = []
    draws = 0
    while len(centres) < count:
        draws += 1
        if draws > 50 * count:
            sys.exit("gen_positions: the box is too full for %d spheres" % count)
        c = tuple(rng.uniform(lo + margin, hi - margin) for lo, hi in box)
        cell = tuple(math.floor(x / spacing) for x in c)
        neighbours = (
            q
            for dx in (-1, 0, 1)
            for dy in (-1, 0, 1)
            for dz in (-1, 0, 1)
            for q in grid.get((cell[0] + dx, cell[1] + dy, cell[2] + dz), ())
        )
        if any(sum((a - b) ** 2 for a, b in zip(c, q)) < min_dist2 for q in neighbours):
            continue
        grid.setdefault(cell, []).append(c)
        centres.append(c)
    return centres, draws


def main():
    centres, draws = place(COUNT, DIAMETER, BOX, SEED)
    with open("constant/kinematicCloudPositions", "w") as f:
        f.write("// cfddem peer benchmark: written by gen_positions.py\n")
        f.write("FoamFile\n{\n    version     2.0;\n    format      ascii;\n")
        f.write("    class       vectorField;\n    object      kinematicCloudPositions;\n}\n\n")
        f.write("%d\n(\n" % len(centres))
        for c in centres:
            f.write("(%.8e %.8e %.8e)\n" % c)
        f.write(")\n")
    volume = math.prod(hi - lo for lo, hi in BOX)
    solid = len(centres) * math.pi / 6 * DIAMETER**3 / volume
    print("placed %d spheres in %d draws, solid fraction %.4f" % (len(centres), draws, solid))


if __name__ == "__main__":
    main()
