#!/usr/bin/env python3
"""Renders a correspondence for looking at: the source body coloured by where its triangles flipped,
the deformed body beside the target. Reads the output of
`cargo run --release --example run_job -- JOB.json OUT_DIR` (deformed_body.obj, triangle_flags.bin).

    python3 scripts/render/correspondence.py SOURCE.obj TARGET.obj OUT_DIR PNG [--view side|front|top]...
"""
import sys
import numpy as np
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
from mpl_toolkits.mplot3d.art3d import Poly3DCollection

from objfile import read_obj


VIEWS = {"side": (0, -90), "front": (0, 0), "back": (0, 180), "top": (90, -90), "three": (20, -50)}


def draw(ax, v, f, colors, view):
    tri = v[f]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    n /= np.linalg.norm(n, axis=1, keepdims=True) + 1e-30
    elev, azim = VIEWS[view]
    e, a = np.radians(elev), np.radians(azim)
    # matplotlib's camera looks from this direction (z up in its frame; we map mesh y to plot z)
    eye = np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])
    nm = n[:, [0, 2, 1]] * np.array([1, -1, 1])
    shade = 0.35 + 0.65 * np.abs(nm @ eye)
    c = colors * shade[:, None]
    pts = tri[:, :, [0, 2, 1]] * np.array([1, -1, 1])
    depth = pts.mean(axis=1) @ eye
    order = np.argsort(depth)
    ax.add_collection3d(Poly3DCollection(pts[order], facecolors=c[order], edgecolors="none"))
    lo, hi = pts.reshape(-1, 3).min(0), pts.reshape(-1, 3).max(0)
    mid, r = (lo + hi) / 2, (hi - lo).max() / 2
    ax.set_xlim(mid[0] - r, mid[0] + r)
    ax.set_ylim(mid[1] - r, mid[1] + r)
    ax.set_zlim(mid[2] - r, mid[2] + r)
    ax.view_init(elev=elev, azim=azim)
    ax.set_axis_off()


def main():
    src, tgt, out, png = sys.argv[1:5]
    views = [a.split("=")[1] for a in sys.argv[5:] if a.startswith("--view=")] or ["side", "front"]
    sv, sf = read_obj(src)
    tv, tf = read_obj(tgt)
    dv, df = read_obj(f"{out}/deformed_body.obj")
    flags = np.frombuffer(open(f"{out}/triangle_flags.bin", "rb").read(), dtype=np.uint8)
    flipped, under = (flags & 1) > 0, (flags & 2) > 0
    col = np.tile([0.75, 0.75, 0.78], (len(df), 1))
    col[under] = [0.55, 0.7, 0.9]
    col[flipped] = [0.95, 0.25, 0.2]
    fig = plt.figure(figsize=(5 * 3, 5 * len(views)))
    for r, view in enumerate(views):
        draw(fig.add_subplot(len(views), 3, 3 * r + 1, projection="3d"), sv, sf, col, view)
        draw(fig.add_subplot(len(views), 3, 3 * r + 2, projection="3d"), dv, df, col, view)
        draw(fig.add_subplot(len(views), 3, 3 * r + 3, projection="3d"), tv, tf, np.tile([0.8, 0.75, 0.65], (len(tf), 1)), view)
    fig.suptitle(f"flipped {flipped.mean():.1%} of all, {flipped[under].mean():.1%} under garments (red: flipped, blue: under garments)")
    plt.tight_layout()
    plt.savefig(png, dpi=60)


main()
