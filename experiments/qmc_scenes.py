#!/usr/bin/env python3
"""Writes configs/scenes/qmc/*.json: one luminaire over one diffuse point, each with its exact pixel value, for
results/qmc (convergence of the samplers and light-sampling strategies on direct light alone).

Each scene: a diffuse receiver plane y = 0 (albedo 0.5), one luminaire of radiance 10 whose own material is
black, a camera 0.3 above the receiver point looking straight down, and a 1 x 1 film: with the point filter the
one camera ray is the camera's axis, so the pixel is exactly the receiver point's outgoing radiance a / pi E.
Nothing else reflects, so v1.0's estimate is its luminaire sample alone. E is exact:
  polygon (Lambert's formula; Arvo 1995, eq. 3.1-3.3): E = L / 2 |sum_i Theta_i (Gamma_i . n)|, Theta_i the angle
    the edge (v_i, v_i+1) subtends at the receiver and Gamma_i the unit normal of the plane through it and the
    edge, for a polygon wholly above the receiver's horizon;
  sphere of radius r, centre at distance d and angle theta from the normal, wholly above the horizon:
    E = pi L (r / d)^2 cos theta.
Usage: experiments/qmc_scenes.py (from the repository root)."""
import json
import math
import os

ALBEDO, LE = 0.5, 10.0
RECEIVER = (0.0, 0.0, 0.0)
OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "configs", "scenes", "qmc")


def sub(a, b):
    return tuple(x - y for x, y in zip(a, b))


def dot(a, b):
    return sum(x * y for x, y in zip(a, b))


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def unit(a):
    n = math.sqrt(dot(a, a))
    return tuple(x / n for x in a)


def lambert(polygon):
    n, total = (0.0, 1.0, 0.0), 0.0
    for i, p in enumerate(polygon):
        u0, u1 = unit(sub(p, RECEIVER)), unit(sub(polygon[(i + 1) % len(polygon)], RECEIVER))
        total += math.acos(max(-1.0, min(1.0, dot(u0, u1)))) * dot(unit(cross(u0, u1)), n)
    return 0.5 * LE * abs(total)


def facing_down(polygon):
    """The polygon wound counter-clockwise as seen from the receiver (its normal toward it)."""
    normal = cross(sub(polygon[1], polygon[0]), sub(polygon[2], polygon[0]))
    centroid = tuple(sum(c) / len(polygon) for c in zip(*polygon))
    return polygon if dot(normal, sub(RECEIVER, centroid)) > 0 else polygon[::-1]


def scene(purpose, light, value):
    return {
        "purpose": purpose,
        "comment": "Written by experiments/qmc_scenes.py, which states the exact formula of analytic_radiance: the "
                   "receiver's outgoing radiance albedo / pi x E, E its irradiance from the luminaire.",
        "camera": {"position": [0.0, 0.3, 0.0], "look_at": [0.0, 0.0, 0.0], "up": [0, 0, 1], "fov_y": 1},
        "film": {"width": 1, "height": 1},
        "materials": {"receiver": {"type": "diffuse", "albedo": ALBEDO}, "black": {"type": "diffuse", "albedo": 0}},
        "shapes": [{"type": "quad", "name": "receiver", "material": "receiver",
                    "vertices": [[-50, 0, -50], [-50, 0, 50], [50, 0, 50], [50, 0, -50]]}, light],
        "analytic_radiance": value,
    }


def main():
    os.makedirs(OUT, exist_ok=True)
    cases = {}
    tri = facing_down([(-0.4, 0.9, -0.3), (0.6, 1.3, -0.2), (0.1, 1.0, 0.7)])
    cases["qmc-triangle"] = ("one tilted triangle luminaire", tri)
    rect = facing_down([(0.1, 1.0, -0.2), (1.1, 1.0, -0.2), (1.1, 1.0, 0.8), (0.1, 1.0, 0.8)])
    cases["qmc-rectangle"] = ("one 1 x 1 rectangle luminaire, offset (one quad: spherical-rectangle sampling)", rect)
    par = facing_down([(-0.3, 1.0, -0.2), (0.7, 1.0, -0.2), (1.3, 1.0, 0.8), (0.3, 1.0, 0.8)])
    cases["qmc-parallelogram"] = ("one parallelogram luminaire (edges at 59 degrees; one quad: two spherical "
                                  "triangles chosen by solid angle)", par)
    for name, (purpose, poly) in cases.items():
        value = ALBEDO / math.pi * lambert(poly)
        kind = "triangles" if len(poly) == 3 else "quad"
        light = {"type": kind, "name": "light", "material": "black", "emission": LE,
                 "vertices": [list(p) for p in poly]}
        if kind == "triangles":
            light["indices"] = [[0, 1, 2]]
        write(name, scene(purpose, light, value))
    # A sphere of radius 0.3 at distance 2, 60 degrees from the receiver's normal.
    th, d, r = math.radians(60.0), 2.0, 0.3
    center = (d * math.sin(th), d * math.cos(th), 0.2)
    dc = sub(center, RECEIVER)
    dist = math.sqrt(dot(dc, dc))
    value = ALBEDO / math.pi * math.pi * LE * (r / dist) ** 2 * dc[1] / dist
    write("qmc-sphere", scene("one sphere luminaire seen 60 degrees off the normal",
                              {"type": "sphere", "name": "light", "material": "black", "emission": LE,
                               "center": list(center), "radius": r}, value))


def write(name, doc):
    with open(os.path.join(OUT, name + ".json"), "w") as f:
        f.write(json.dumps(doc, indent=1) + "\n")
    print(f"{name}: analytic_radiance {doc['analytic_radiance']!r}")


if __name__ == "__main__":
    main()
