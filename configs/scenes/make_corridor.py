#!/usr/bin/env python3
"""Writes corridor-lights.json (to standard output): a closed corridor 40 m long, 2.4 m wide and 3 m high (in
mm, as the other scenes), its ceiling carrying 1024 square lights of 60 x 60 mm in 4 rows of 256, 156.25 mm
apart along its length, 1 mm under the ceiling and facing down. Light k (row by row, then along the corridor)
has rank r = (37 k + 11) mod 1024 (a bijection, so bright and dim lights alternate everywhere) and radiance
proportional to 10^(r / 1023): one order of magnitude, mean about 2.6 times the dimmest. The camera stands
0.5 m inside one end, 1.6 m up, looking down the corridor and slightly down, a 2:1 image with an 84-degree
horizontal field of view: it sees most of the corridor and most of its lights, each point of which is lit mostly
by the few lights within a few metres (the many-light regime of Conty Estevez and Kulla 2018, pbrt-v4's
BVHLightSampler and Cycles' light tree).

    python3 configs/scenes/make_corridor.py > configs/scenes/corridor-lights.json
"""
from scene_layout import dump

LENGTH, WIDTH, HEIGHT = 40000.0, 2400.0, 3000.0
ROWS, PER_ROW, SIDE = 4, 256, 60.0
ROW_X = (450.0, 950.0, 1450.0, 1950.0)
SPREAD = 10.0
LE = (4.0, 3.6, 3.0)  # a warm white; times each light's factor


def fmt(x):
    return float(f"{x:.6g}")


def quad(name, material, vertices, emission=None):
    q = {"type": "quad", "name": name, "material": material, "vertices": [[fmt(c) for c in v] for v in vertices]}
    if emission is not None:
        q["emission"] = [fmt(c) for c in emission]
    return q


def walls():
    L, W, H = LENGTH, WIDTH, HEIGHT
    # Each quad's corners wound so that its geometric normal faces into the corridor (surfaces are two-sided
    # anyway).
    yield quad("floor", "floor", [(0, 0, 0), (0, 0, L), (W, 0, L), (W, 0, 0)])
    yield quad("ceiling", "ceiling", [(0, H, 0), (W, H, 0), (W, H, L), (0, H, L)])
    yield quad("left wall", "wall", [(0, 0, 0), (0, H, 0), (0, H, L), (0, 0, L)])
    yield quad("right wall", "wall", [(W, 0, 0), (W, 0, L), (W, H, L), (W, H, 0)])
    yield quad("far end", "end", [(0, 0, L), (0, H, L), (W, H, L), (W, 0, L)])
    yield quad("near end", "end", [(0, 0, 0), (W, 0, 0), (W, H, 0), (0, H, 0)])


def lights():
    count = ROWS * PER_ROW
    factors = [SPREAD ** (((37 * k + 11) % count) / (count - 1)) for k in range(count)]
    step = LENGTH / PER_ROW
    y, h = HEIGHT - 1.0, SIDE / 2.0
    k = 0
    for row, x in enumerate(ROW_X):
        for i in range(PER_ROW):
            z = step * (i + 0.5)
            # Facing down: wound clockwise seen from below.
            corners = [(x - h, y, z - h), (x + h, y, z - h), (x + h, y, z + h), (x - h, y, z + h)]
            yield quad(f"light {k} (row {row}, {i})", "light", corners, [factors[k] * c for c in LE])
            k += 1


def scene():
    return {
        "comment": "A corridor 40 m long, 2.4 m wide and 3 m high, closed at both ends, lit by 1024 square ceiling "
        "lights of 60 x 60 mm in 4 rows of 256, radiance over one order of magnitude scattered by the rank "
        "(37 k + 11) mod 1024. Diffuse surfaces: a grey floor, white ceiling, warm walls. The camera looks down the "
        "corridor from 0.5 m inside one end. Written by make_corridor.py beside this file, which says so in full. "
        "Expected: from any point the few lights within a few metres carry most of the light, which a light BVH "
        "finds (it weighs distance and orientation) and power or uniform selection spread over all 1024.",
        "purpose": "1024 small lights spread along a 40 m corridor, each point lit by the few near it: the many-light "
        "regime",
        "camera": {"position": [fmt(WIDTH / 2), 1600.0, 500.0], "direction": [0.0, -0.12, 1.0], "up": [0.0, 1.0, 0.0],
                   "focal_length": 20.0, "film_size": [36.0, 18.0]},
        "film": {"width": 384, "height": 192},
        "materials": {
            "floor": {"type": "diffuse", "albedo": [0.45, 0.45, 0.45]},
            "ceiling": {"type": "diffuse", "albedo": [0.75, 0.75, 0.75]},
            "wall": {"type": "diffuse", "albedo": [0.65, 0.6, 0.5]},
            "end": {"type": "diffuse", "albedo": [0.3, 0.35, 0.5]},
            "light": {"type": "diffuse", "albedo": [0.8, 0.8, 0.8]},
        },
        "shapes": list(walls()) + list(lights()),
    }


if __name__ == "__main__":
    print(dump(scene()))
