#!/usr/bin/env python3
"""Renders a transfer's result for the docs: the target body with the transferred garments, from the
front and from the side (and the deformed source body beside the target). Reads the output folder of
`cargo run --release --example run_job -- JOB.json OUT_DIR` (target.obj, <garment>.obj,
deformed_body.obj, triangle_flags.bin, report.json).

    python3 scripts/render/transfer.py OUT_DIR PNG --front=-z|+z [--title TEXT]
"""
import json
import sys
import numpy as np
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.collections import PolyCollection

from objfile import read_obj

COLORS = [(0.25, 0.45, 0.85), (0.85, 0.45, 0.2), (0.3, 0.7, 0.4)]
# garment triangles turned over against the body (SPEC section 5 `garment_turned`), from the
# run's <garment>.cosines.json
TURNED = (0.95, 0.1, 0.1)


def turned(out, name, count):
    """Per triangle, whether it is turned over (c_src and c_out beyond +-0.5 on opposite sides)."""
    try:
        c = json.load(open(f"{out}/{name}.cosines.json"))
    except FileNotFoundError:
        return np.zeros(count, bool)
    s, o = np.array(c["source"]), np.array(c["result"])
    return ((s > 0.5) & (o < -0.5)) | ((s < -0.5) & (o > 0.5))


def project(v, view):
    """Orthographic camera: returns screen x, screen y and depth (larger = nearer) per vertex."""
    right, up, toward = view
    return v @ right, v @ up, v @ toward


def draw(ax, meshes, view):
    polys, colors, depths = [], [], []
    light = np.array([0.3, 0.5, 0.8])
    light /= np.linalg.norm(light)
    for v, f, color, lit_both, *marked in meshes:
        marked = marked[0] if marked else np.zeros(len(f), bool)
        x, y, z = project(v, view)
        tri = np.stack([v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]], 1)
        n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        n /= np.linalg.norm(n, axis=1, keepdims=True) + 1e-30
        cam_n = np.stack([n @ view[0], n @ view[1], n @ view[2]], 1)
        facing = cam_n[:, 2] > 0
        keep = facing | lit_both
        shade = 0.35 + 0.65 * np.clip(np.abs(cam_n @ light), 0, 1)
        for k in np.where(keep)[0]:
            polys.append(np.stack([x[f[k]], y[f[k]]], 1))
            colors.append(tuple(np.array(TURNED if marked[k] else color) * shade[k]) + (1.0,))
            depths.append(z[f[k]].mean())
    order = np.argsort(depths)
    ax.add_collection(PolyCollection([polys[i] for i in order], facecolors=[colors[i] for i in order], edgecolors="none"))
    allxy = np.concatenate(polys)
    lo, hi = allxy.min(0), allxy.max(0)
    pad = 0.05 * (hi - lo).max()
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_aspect("equal")
    ax.axis("off")


def main():
    out, png = sys.argv[1], sys.argv[2]
    front = next((a.split("=")[1] for a in sys.argv[3:] if a.startswith("--front=")), "+z")
    title = next((a.split("=", 1)[1] for a in sys.argv[3:] if a.startswith("--title=")), "")
    report = json.load(open(f"{out}/report.json"))
    target = read_obj(f"{out}/target.obj")
    garments = [read_obj(f"{out}/{m['garment']}.obj") for m in report["metrics"]]
    sign = -1.0 if front == "-z" else 1.0
    up = np.array([0.0, 1.0, 0.0])
    toward = np.array([0.0, 0.0, sign])  # the camera looks at the front
    front_view = (np.cross(up, toward), up, toward)
    side = np.array([1.0, 0.0, 0.0]) * sign
    side_view = (np.cross(up, side), up, side)
    meshes = [(target[0], target[1], (0.85, 0.78, 0.65), False)]
    names = [m["garment"] for m in report["metrics"]]
    meshes += [(v, f, COLORS[k % len(COLORS)], True, turned(out, names[k], len(f))) for k, (v, f) in enumerate(garments)]
    below = np.array([0.0, -1.0, 0.0])
    below_view = (np.cross(toward, below), toward, below)
    fig, axes = plt.subplots(1, 3, figsize=(18, 6))
    draw(axes[0], meshes, front_view)
    axes[0].set_title("front")
    draw(axes[1], meshes, side_view)
    axes[1].set_title("side")
    draw(axes[2], meshes, below_view)
    axes[2].set_title("from below (red: garment triangles turned over)")
    c = report["correspondence"]
    lines = [title] if title else []
    for m in report["metrics"]:
        lines.append(f"{m['garment']}: penetration {m['penetration_rate']:.1%}, edge stretch p95 {m['edge_stretch']:.2f}, "
                     f"hems {' / '.join(f'{h:.2f}' for h in m['hem_planarity'])}, turned {m.get('garment_turned', 0):.1%}")
    lines.append(f"correspondence: flipped {c['flipped_triangles']:.1%} (under garments {c['flipped_under_garments']:.1%}), area ratio {c['area_ratio']:.2f}")
    fig.suptitle("\n".join(lines), fontsize=10)
    plt.tight_layout()
    plt.savefig(png, dpi=80)


main()
