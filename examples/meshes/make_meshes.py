#!/usr/bin/env python3
"""Writes the example meshes (ASCII STL, metres) that docs/usage.md and the tests use:

  box.stl               the paper's container as a closed box, [-0.095, 0.095]^2 x [0, 0.30]: 12 triangles
  cylinder-N.stl        the paper's cylinder (radius 0.095 m, 0.30 m tall) as N flat facets
                        around it (circumscribed: each facet touches the circle at its middle),
                        with its bottom as a fan of N triangles; open at the top
  cube.stl              a cube of 1 cm side about the origin (a projectile's shape, scaled)
  cone.stl              a cone of base radius and height 1, apex at the origin, 64 facets
  icosphere-N.stl       a sphere of radius 1 about the origin as N triangles (an icosahedron
                        subdivided, its vertices on the sphere): 80, 320, 1280

python3 examples/meshes/make_meshes.py [folder]    (default: the script's folder)
"""
import math
import os
import sys


def write(path, tris, name):
    with open(path, "w") as f:
        f.write(f"solid {name}\n")
        for a, b, c in tris:
            f.write("facet normal 0 0 0\n outer loop\n")
            for p in (a, b, c):
                f.write(f"  vertex {p[0]!r} {p[1]!r} {p[2]!r}\n")
            f.write(" endloop\nendfacet\n")
        f.write(f"endsolid {name}\n")


def box(h, z):
    v = lambda i: (h if i & 1 else -h, h if i & 2 else -h, z if i & 4 else 0.0)
    quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]]
    return [(v(q[0]), v(q[i]), v(q[i + 1])) for q in quads for i in (1, 2)]


def open_box(h, z):
    """The box without its lid (a container open at the top)."""
    return [t for t in box(h, z) if not all(p[2] == z for p in t)]


def cylinder(n, r, z):
    # Circumscribed: the facets' middles on the circle, their corners at r / cos(pi / n).
    rc = r / math.cos(math.pi / n)
    ring = [(rc * math.cos(2 * math.pi * (k + 0.5) / n), rc * math.sin(2 * math.pi * (k + 0.5) / n)) for k in range(n)]
    tris = []
    for k in range(n):
        (x0, y0), (x1, y1) = ring[k], ring[(k + 1) % n]
        tris.append(((0.0, 0.0, 0.0), (x1, y1, 0.0), (x0, y0, 0.0)))
        tris.append(((x0, y0, 0.0), (x1, y1, 0.0), (x1, y1, z)))
        tris.append(((x0, y0, 0.0), (x1, y1, z), (x0, y0, z)))
    return tris


def cube(s):
    h = 0.5 * s
    return [tuple((p[0], p[1], p[2] - h) for p in t) for t in box(h, s)]


def cone(n):
    ring = [(math.cos(2 * math.pi * k / n), math.sin(2 * math.pi * k / n), 1.0) for k in range(n)]
    tris = []
    for k in range(n):
        a, b = ring[k], ring[(k + 1) % n]
        tris.append(((0.0, 0.0, 0.0), b, a))
        tris.append(((0.0, 0.0, 1.0), a, b))
    return tris


def icosphere(levels):
    t = (1.0 + 5.0 ** 0.5) / 2.0
    v = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t),
         (0, -1, -t), (0, 1, -t), (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    unit = lambda p: tuple(x / math.sqrt(sum(y * y for y in p)) for x in p)
    v = [unit(p) for p in v]
    f = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4),
         (11, 10, 2), (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8),
         (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    for _ in range(levels):
        mid = {}
        def m(a, b):
            key = (min(a, b), max(a, b))
            if key not in mid:
                v.append(unit(tuple((x + y) / 2 for x, y in zip(v[a], v[b]))))
                mid[key] = len(v) - 1
            return mid[key]
        f = [g for a, b, c in f for g in ((a, m(a, b), m(c, a)), (b, m(b, c), m(a, b)),
                                          (c, m(c, a), m(b, c)), (m(a, b), m(b, c), m(c, a)))]
    return [(v[a], v[b], v[c]) for a, b, c in f]


if __name__ == "__main__":
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.dirname(os.path.abspath(__file__))
    write(os.path.join(out, "box.stl"), box(0.095, 0.30), "box")
    for n in (12, 24, 48, 96):
        write(os.path.join(out, f"cylinder-{n}.stl"), cylinder(n, 0.095, 0.30), f"cylinder{n}")
    write(os.path.join(out, "cube.stl"), cube(0.01), "cube")
    write(os.path.join(out, "cone.stl"), cone(64), "cone")
    for levels in (1, 2, 3):
        n = 20 * 4 ** levels
        write(os.path.join(out, f"icosphere-{n}.stl"), icosphere(levels), f"icosphere{n}")
