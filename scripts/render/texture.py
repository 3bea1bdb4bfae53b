#!/usr/bin/env python3
"""Renders the texture stage for the docs (issue 5, like the paper's Figures 1 and 7): the shirt with a
built-in texture on the source body through its own UVs, on the target through the source UVs
(before), through the solved UVs (after), and through the UVs solved with a weight dab (after with
weights). Reads two output folders of `cargo run --release --example run_job -- JOB.json OUT_DIR`
(the same job without and with the dab): target.obj, <garment>.obj, <garment>.uvs.json and the
built-in textures <garment>.<texture>.png (the logo is placed by the dab, so it is read from the
folder with the dab).

    python3 scripts/render/texture.py PLAIN_DIR DAB_DIR SOURCE_BODY.obj SOURCE_GARMENT.obj PNG \
        --texture=checker|logo [--garment=shirt] [--dab=x,y,z,radius] [--weight=W]
"""
import json
import sys
import numpy as np
import matplotlib
matplotlib.use("Agg")
import matplotlib.image as mpimg
import matplotlib.pyplot as plt
from matplotlib.collections import PolyCollection

from objfile import read_obj

SUBDIVISIONS = 6  # each garment triangle is drawn as 36 flat pieces, each with its texel's colour
BODY = (0.85, 0.78, 0.65)


def arg(name, default=None):
    return next((a.split("=", 1)[1] for a in sys.argv[6:] if a.startswith(f"--{name}=")), default)


def sample(image, uv):
    """Nearest texel at UVs (glTF: v down, rows top to bottom), repeating, like Image::sample."""
    h, w = image.shape[:2]
    x = np.minimum((np.mod(uv[:, 0], 1.0) * w).astype(int), w - 1)
    y = np.minimum((np.mod(uv[:, 1], 1.0) * h).astype(int), h - 1)
    return image[y, x, :3]


def pieces(n):
    """Barycentric corners (#pieces x 3 x 3) of a triangle split into n^2 pieces."""
    out = []
    for i in range(n):
        for j in range(n - i):
            a, b, c = (i, j), (i + 1, j), (i, j + 1)
            out.append([a, b, c])
            if i + j < n - 1:
                out.append([(i + 1, j), (i + 1, j + 1), (i, j + 1)])
    bary = np.array([[[1 - (p + q) / n, p / n, q / n] for p, q in tri] for tri in out])
    return bary


def view_from(toward):
    toward = toward / np.linalg.norm(toward)
    up = np.array([0.0, 1.0, 0.0])
    up = up - toward * (up @ toward)
    up /= np.linalg.norm(up)
    return np.cross(up, toward), up, toward


def draw(ax, body, garment, tri_uvs, uvs, image, view, title):
    right, up, toward = view
    light = 0.3 * right + 0.5 * up + 0.8 * toward
    light /= np.linalg.norm(light)
    polys, colors, depths = [], [], []
    # the body, flat shaded
    v, f = body
    tri = v[f]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    n /= np.linalg.norm(n, axis=1, keepdims=True) + 1e-30
    facing = n @ toward > 0
    shade = 0.35 + 0.65 * np.clip(np.abs(n @ light), 0, 1)
    for k in np.where(facing)[0]:
        polys.append(np.stack([tri[k] @ right, tri[k] @ up], 1))
        colors.append(tuple(np.array(BODY) * shade[k]) + (1.0,))
        depths.append((tri[k] @ toward).mean())
    # the garment, both sides, each triangle in pieces coloured by the texture
    gv, gf = garment
    bary = pieces(SUBDIVISIONS)
    gtri = gv[gf]
    gn = np.cross(gtri[:, 1] - gtri[:, 0], gtri[:, 2] - gtri[:, 0])
    gn /= np.linalg.norm(gn, axis=1, keepdims=True) + 1e-30
    gshade = 0.35 + 0.65 * np.clip(np.abs(gn @ light), 0, 1)
    uvt = uvs[tri_uvs]  # #F x 3 x 2
    for k in range(len(gf)):
        corners = bary @ gtri[k]  # #pieces x 3 x 3
        centre_uv = bary.mean(1) @ uvt[k]
        rgb = sample(image, centre_uv) * gshade[k]
        for c, col in zip(corners, rgb):
            polys.append(np.stack([c @ right, c @ up], 1))
            colors.append(tuple(np.clip(col, 0, 1)) + (1.0,))
            depths.append((c @ toward).mean() + 1e-4)
    order = np.argsort(depths)
    ax.add_collection(PolyCollection([polys[i] for i in order], facecolors=[colors[i] for i in order], edgecolors="none"), autolim=False)
    # frame the garment (not the whole body), with a margin
    ax.update_datalim(np.stack([gtri.reshape(-1, 3) @ right, gtri.reshape(-1, 3) @ up], 1))
    ax.set_aspect("equal", adjustable="datalim")
    ax.margins(0.15)
    ax.autoscale_view()
    ax.axis("off")
    ax.set_title(title, fontsize=9)


def main():
    plain, dabbed, source_body, source_garment, png = sys.argv[1:6]
    texture = arg("texture", "checker")
    name = arg("garment", "shirt")
    dab = [float(x) for x in arg("dab", "0,4.35216,1.49376,0.6").split(",")]
    image = mpimg.imread(f"{dabbed}/{name}.{texture}.png")
    src_v, src_f = read_obj(source_garment)
    target = read_obj(f"{plain}/target.obj")
    moved = read_obj(f"{plain}/{name}.obj")
    before = json.load(open(f"{plain}/{name}.uvs.json"))
    after_dab = json.load(open(f"{dabbed}/{name}.uvs.json"))
    tri_uvs = np.array(before["triangle_uvs"])
    source_uvs, after, with_dab = (np.array(x) for x in (before["source_uvs"], before["uvs"], after_dab["uvs"]))
    # camera: the target from the direction the garment's brushed point faces there
    centre = np.array(dab[:3])
    nearest = np.argmin(np.linalg.norm(src_v - centre, axis=1))
    normals = np.zeros_like(moved[0])
    t = moved[0][moved[1]]
    fn = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
    for c in range(3):
        np.add.at(normals, moved[1][:, c], fn)
    toward = normals[nearest] * np.array([1.0, 0.3, 1.0])
    report = json.load(open(f"{plain}/report.json"))["metrics"][0]
    report_dab = json.load(open(f"{dabbed}/report.json"))["metrics"][0]
    fig, axes = plt.subplots(1, 4, figsize=(16, 4.6))
    draw(axes[0], read_obj(source_body), (src_v, src_f), tri_uvs, source_uvs, image, view_from(np.array([0.0, 0.0, 1.0])), "source: the human, its own UVs")
    b = report["texture_before"]
    draw(axes[1], target, moved, tri_uvs, source_uvs, image, view_from(toward),
         f"before: source UVs on the cow\nanisotropy {b['texture_anisotropy']:.2f}, scale spread {b['texture_scale_spread']:.3f}")
    draw(axes[2], target, moved, tri_uvs, after, image, view_from(toward),
         f"after: UVs solved (eq. 4)\nanisotropy {report['texture_anisotropy']:.2f}, scale spread {report['texture_scale_spread']:.3f}, flips {report['uv_flips']}")
    w = report_dab["texture_anisotropy_weighted"]
    draw(axes[3], target, read_obj(f"{dabbed}/{name}.obj"), tri_uvs, with_dab, image, view_from(toward),
         f"after, chest dab of weight {float(arg('weight', '10')):g}\nanisotropy in the dab {w:.3f} (before {report_dab['texture_before']['texture_anisotropy_weighted']:.2f}), whole {report_dab['texture_anisotropy']:.2f}")
    fig.suptitle(f"{name} human -> cow, {texture} texture, mode {report['texture_solve']['mode']}", fontsize=10)
    plt.tight_layout()
    plt.savefig(png, dpi=90)


main()
