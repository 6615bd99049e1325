#!/usr/bin/env python3
"""Writes cornell-many-lights.json (to standard output): the measured Cornell box with its light replaced by 64
square lights of 40 x 40 mm, 16 on each of the ceiling, the back wall and the two side walls, each a 4 x 4 grid
facing into the box. Light k (in the order ceiling, back, right, left; rows then columns) has rank
r = (37 k + 11) mod 64 (a bijection, so bright and dim lights alternate over every surface) and power
P_k proportional to 1000^(r / 63): the powers span three orders of magnitude, and they sum to the measured
light's (radiance [17, 12, 4] over 130 x 105 mm), each light keeping its colour. With the argument 1024 it writes
cornell-many-lights-1024.json instead: 1024 lights of 10 x 10 mm, a 16 x 16 grid on each surface over the same
extent, rank (37 k + 11) mod 1024, the same total power.

    python3 configs/scenes/make_many_lights.py > configs/scenes/cornell-many-lights.json
    python3 configs/scenes/make_many_lights.py 1024 > configs/scenes/cornell-many-lights-1024.json
"""
from scene_layout import dump
import sys

COUNT = int(sys.argv[1]) if len(sys.argv) > 1 else 64
if COUNT not in (64, 1024):
    sys.exit("make_many_lights.py: expected 64 or 1024 lights")
GRID = {64: 4, 1024: 16}[COUNT]  # per surface, GRID x GRID
SIDE, SPREAD = 40.0 * 4 / GRID, 1000.0
MEASURED_LE, MEASURED_AREA = (17.0, 12.0, 4.0), 130.0 * 105.0

# Each surface: its fixed coordinate, the axes a and b the grid spans (a x b is the normal into the box), and
# the ranges of the grid's centres along a and b.
SURFACES = [
    ("ceiling", (1, 548.3), (0, 2), (70.0, 486.0), (70.0, 490.0)),  # normal -y: a = x, b = z
    ("back", (2, 558.7), (1, 0), (70.0, 478.0), (70.0, 486.0)),  # normal -z: a = y, b = x
    ("right", (0, 0.5), (1, 2), (70.0, 478.0), (70.0, 490.0)),  # normal +x: a = y, b = z
    ("left", (0, 545.0), (2, 1), (70.0, 490.0), (70.0, 478.0)),  # normal -x: a = z, b = y (the wall is at x >= 549.6)
]


def fmt(x):
    return float(f"{x:.6g}")


def lights():
    total = sum(SPREAD ** (r / (COUNT - 1)) for r in range(COUNT))
    scale = MEASURED_AREA / (SIDE * SIDE) / total
    k = 0
    for name, (fixed_axis, fixed), (a, b), (a0, a1), (b0, b1) in SURFACES:
        for i in range(GRID):
            for j in range(GRID):
                ca, cb = a0 + (a1 - a0) * i / (GRID - 1.0), b0 + (b1 - b0) * j / (GRID - 1.0)
                h = SIDE / 2.0
                corners = []
                for da, db in ((-h, -h), (h, -h), (h, h), (-h, h)):
                    p = [0.0, 0.0, 0.0]
                    p[fixed_axis], p[a], p[b] = fixed, ca + da, cb + db
                    corners.append([fmt(c) for c in p])
                r = (37 * k + 11) % COUNT
                s = scale * SPREAD ** (r / (COUNT - 1))
                yield {"type": "quad", "name": f"light {k} ({name} {i} {j})", "material": "light",
                       "emission": [fmt(s * c) for c in MEASURED_LE], "vertices": corners}
                k += 1


def scene():
    if COUNT == 1024:
        return {
            "extends": "cornell-box.json",
            "comment": "Geometry: the measured Cornell box of configs/scenes/cornell-box.json (Cornell Program of "
            "Computer Graphics, 'Cornell Box Data', graphics.cornell.edu/online/box/data.html). Its light is removed "
            "and 1024 square lights of 10 x 10 mm take its place, 256 on each of the ceiling, the back wall and the "
            "two side walls, each surface's a 16 x 16 grid over the extent of cornell-many-lights' 4 x 4 one, facing "
            "into the box. Light k has rank r = (37 k + 11) mod 1024 and power proportional to 1000^(r/1023), three "
            "orders of magnitude, the powers summing to the measured light's, in its colour. Written by "
            "make_many_lights.py 1024 beside this file. Expected: as cornell-many-lights, with 16 times the lights "
            "for the selection to choose among.",
            "purpose": "1024 small lights over three orders of magnitude of power in one box",
            "shapes": [{"name": "light", "remove": True}] + list(lights()),
        }
    return {
        "extends": "cornell-box.json",
        "comment": "Geometry: the measured Cornell box of configs/scenes/cornell-box.json (Cornell Program of "
        "Computer Graphics, 'Cornell Box Data', graphics.cornell.edu/online/box/data.html). Its light is removed "
        "and 64 square lights of 40 x 40 mm take its place, 16 on each of the ceiling, the back wall and the two "
        "side walls (0.5 mm in front of the ceiling, back and right walls, at x = 545 in front of the slanted left "
        "one), each surface's a 4 x 4 grid facing into the box. Light k has rank r = (37 k + 11) mod 64 and power "
        "proportional to 1000^(r/63), three orders of magnitude, the powers summing to the measured light's, in its "
        "colour. Written by make_many_lights.py beside this file, which says so in full. Expected: choosing the "
        "light by power wastes samples on bright lights far from or facing away from a point; a light BVH, which "
        "weighs distance and orientation, does better, and uniform selection worst.",
        "purpose": "64 small lights over three orders of magnitude of power: which light to sample matters",
        "shapes": [{"name": "light", "remove": True}] + list(lights()),
    }


if __name__ == "__main__":
    print(dump(scene()))
