#!/usr/bin/env python3
"""Stomach meshes made outside the project's generator (plain Python, no magscan code), for
held-out evaluation and for the world's large-stomach regression test.

    python3 tests/data/make_meshes.py      # writes tests/data/*.obj (millimetres; load with scale 0.001)

Each mesh is a UV sphere deformed analytically, closed (two poles), outward-facing triangles:
* bean_900ml.obj: a kidney bean, 197 x 108 x 80 mm, about 900 ml (a water-distended stomach);
* bean_300ml.obj: the same form scaled to about 300 ml;
* cascade_600ml.obj: a cascade stomach (fundus folded back over the body), about 600 ml.

and, for choosing among trained policies (never for the held-out figures), four more of the same two forms
with other proportions and volumes (configs/stomachs_validation.txt):
* validation_bean_500ml.obj, validation_bean_700ml.obj, validation_cascade_400ml.obj,
  validation_cascade_800ml.obj.
"""
import math
import os

HERE = os.path.dirname(os.path.abspath(__file__))


def uv_surface(point, rings=80, segments=96):
    """Vertices and triangles of a closed surface point(u, v), u in [0, pi] (pole to pole), v in [0, 2pi)."""
    verts = [point(0.0, 0.0)]
    for i in range(1, rings):
        u = math.pi * i / rings
        for j in range(segments):
            verts.append(point(u, 2 * math.pi * j / segments))
    verts.append(point(math.pi, 0.0))
    tris = []
    ring = lambda i, j: 1 + (i - 1) * segments + (j % segments)
    for j in range(segments):
        tris.append((0, ring(1, j), ring(1, j + 1)))
    for i in range(1, rings - 1):
        for j in range(segments):
            a, b, c, d = ring(i, j), ring(i, j + 1), ring(i + 1, j), ring(i + 1, j + 1)
            tris.append((a, c, b))
            tris.append((b, c, d))
    last = len(verts) - 1
    for j in range(segments):
        tris.append((last, ring(rings - 1, j + 1), ring(rings - 1, j)))
    return verts, tris


def volume(verts, tris):
    v = 0.0
    for a, b, c in tris:
        (ax, ay, az), (bx, by, bz), (cx, cy, cz) = verts[a], verts[b], verts[c]
        v += ax * (by * cz - bz * cy) - ay * (bx * cz - bz * cx) + az * (bx * cy - by * cx)
    return v / 6.0


def orient_outward(verts, tris):
    return tris if volume(verts, tris) > 0 else [(a, c, b) for a, b, c in tris]


def fit_box(verts, size):
    """Scales each axis so the bounding box is `size` (mm) and centres it at the origin."""
    lo = [min(p[k] for p in verts) for k in range(3)]
    hi = [max(p[k] for p in verts) for k in range(3)]
    return [tuple((p[k] - (lo[k] + hi[k]) / 2) * size[k] / (hi[k] - lo[k]) for k in range(3)) for p in verts]


def bean(u, v):
    """A kidney bean along y: an ellipsoid whose axis is bent in the x-y plane, thinner at the ends."""
    y = -math.cos(u)
    r = math.sin(u) * (1.0 - 0.05 * y * y)
    x = 0.55 * r * math.cos(v) + 0.35 * (1 - y * y)  # the bend: the middle bulges to +x
    z = 0.42 * r * math.sin(v)
    return (x, y, z)


def cascade(u, v):
    """A body along y with the fundus (y > 0.3) folded back over it towards -z."""
    y = -math.cos(u)
    r = math.sin(u) * (0.8 + 0.2 * math.cos(3 * y))
    x, z = 0.5 * r * math.cos(v), 0.4 * r * math.sin(v)
    if y > 0.3:
        a = (y - 0.3) * 1.6  # fold angle grows towards the fundus
        y, z = 0.3 + (y - 0.3) * math.cos(a) - z * math.sin(a) * 0.3, z * math.cos(a) - (y - 0.3) * math.sin(a)
    return (x, y, z)


def write_obj(name, verts, tris, comment):
    path = os.path.join(HERE, name)
    with open(path, "w") as f:
        f.write(f"# {comment}\n# made by tests/data/make_meshes.py (not magscan's generator); millimetres\n")
        for x, y, z in verts:
            f.write(f"v {x:.4f} {y:.4f} {z:.4f}\n")
        for a, b, c in tris:
            f.write(f"f {a + 1} {b + 1} {c + 1}\n")
    return path


def scaled_to(verts, tris, ml):
    s = (ml * 1000.0 / volume(verts, tris)) ** (1 / 3)
    return [(x * s, y * s, z * s) for x, y, z in verts]


def main():
    v, t = uv_surface(bean)
    v = fit_box(v, (108.0, 197.0, 80.0))
    t = orient_outward(v, t)
    write_obj("bean_900ml.obj", v, t, f"bean stomach 108 x 197 x 80 mm, {volume(v, t) / 1000:.0f} ml")
    v3 = scaled_to(v, t, 300.0)
    write_obj("bean_300ml.obj", v3, t, f"bean stomach scaled to {volume(v3, t) / 1000:.0f} ml")
    c, ct = uv_surface(cascade)
    c = fit_box(c, (95.0, 150.0, 75.0))
    ct = orient_outward(c, ct)
    c = scaled_to(c, ct, 600.0)
    write_obj("cascade_600ml.obj", c, ct, f"cascade stomach, {volume(c, ct) / 1000:.0f} ml")
    # The validation meshes: other boxes (so other proportions) before scaling to the volume.
    for form, box, ml in [(bean, (100.0, 175.0, 70.0), 500.0), (bean, (125.0, 185.0, 95.0), 700.0),
                          (cascade, (85.0, 140.0, 70.0), 400.0), (cascade, (105.0, 170.0, 85.0), 800.0)]:
        m, mt = uv_surface(form)
        m = fit_box(m, box)
        mt = orient_outward(m, mt)
        m = scaled_to(m, mt, ml)
        name = f"validation_{form.__name__}_{ml:.0f}ml.obj"
        write_obj(name, m, mt, f"{form.__name__} stomach, box {box[0]:.0f} x {box[1]:.0f} x {box[2]:.0f} mm scaled to {volume(m, mt) / 1000:.0f} ml (validation)")


if __name__ == "__main__":
    main()
