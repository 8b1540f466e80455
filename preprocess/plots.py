#!/usr/bin/env python3
"""PNG views of a case folder: the solid and fluid boundaries coloured by tag, the fibres and
c_buf on a long-axis section. Usage: plots.py OUTPUT_DIR (reads case_folder from its summary)."""

import json
import re
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: E402

# Boundary ids of common/mesh_tags.h, for the legend.
FACE_NAMES = {1: "epicardium", 2: "PV section (solid)", 3: "aortic section (solid)",
              12: "PV inlets", 13: "aortic outlet", 20: "Σ", 30: "base", 40: "obstacle",
              50: "clamped", 51: "loaded"}
COLOURS = {1: "#c44e52", 2: "#55a868", 3: "#8172b2", 12: "#55a868", 13: "#8172b2",
           20: "#4c72b0", 30: "#dd8452", 40: "#937860", 50: "#da8bc3", 51: "#ccb974"}


def read_msh(path):
    """Points, and boundary triangles with tags, of an MSH 2.2 ASCII file."""
    lines = Path(path).read_text().split("\n")
    i = lines.index("$Nodes")
    n = int(lines[i + 1])
    points = np.array([[float(x) for x in l.split()[1:4]] for l in lines[i + 2:i + 2 + n]])
    j = lines.index("$Elements")
    m = int(lines[j + 1])
    faces, tags = [], []
    for l in lines[j + 2:j + 2 + m]:
        f = l.split()
        if f[1] == "2":
            tags.append(int(f[3]))
            faces.append([int(x) - 1 for x in f[5:8]])
    return points, np.array(faces), np.array(tags)


def read_vtu_array(path, name):
    text = Path(path).read_text()
    match = re.search(r'<DataArray[^>]*Name="%s"[^>]*>(.*?)</DataArray>' % name, text, re.S)
    return None if match is None else np.array(match.group(1).split(), dtype=float)


def draw_faces(ax, points, faces, tags, title):
    mm = 1e3 * points
    for tag in sorted(set(tags)):
        tri = mm[faces[tags == tag]]
        alpha = 0.25 if tag in (1, 20) else 0.9
        ax.add_collection3d(Poly3DCollection(tri, facecolor=COLOURS.get(tag, "grey"), edgecolor="k",
                                             linewidth=0.05, alpha=alpha, label=FACE_NAMES.get(tag, str(tag))))
    lo, hi = mm.min(axis=0), mm.max(axis=0)
    c, r = 0.5 * (lo + hi), 0.5 * (hi - lo).max()
    ax.set_xlim(c[0] - r, c[0] + r)
    ax.set_ylim(c[1] - r, c[1] + r)
    ax.set_zlim(c[2] - r, c[2] + r)
    ax.set_title(title)
    ax.set_xlabel("x [mm]")
    ax.set_zlabel("z [mm]")
    handles = [plt.Rectangle((0, 0), 1, 1, color=COLOURS.get(t, "grey")) for t in sorted(set(tags))]
    ax.legend(handles, [FACE_NAMES.get(t, str(t)) for t in sorted(set(tags))], loc="upper left", fontsize=7)


def main(out):
    summary = json.loads((Path(out) / "summary.json").read_text())
    case = Path(summary["case_folder"])
    panels = [p for p in ("solid", "fluid") if (case / f"{p}.msh").exists()]
    fig = plt.figure(figsize=(6 * (len(panels) + 1), 6))
    for k, part in enumerate(panels):
        ax = fig.add_subplot(1, len(panels) + 1, k + 1, projection="3d")
        points, faces, tags = read_msh(case / f"{part}.msh")
        draw_faces(ax, points, faces, tags, f"{part} mesh: boundary tags")
    if "solid" in panels:
        points, _, _ = read_msh(case / "solid.msh")
        f0 = read_vtu_array(case / "solid.vtu", "f0").reshape(-1, 3)
        c_buf = read_vtu_array(case / "solid.vtu", "c_buf")
        ax = fig.add_subplot(1, len(panels) + 1, len(panels) + 1)
        mm = 1e3 * points
        near = np.abs(mm[:, 1]) < 0.06 * (mm[:, 1].max() - mm[:, 1].min()) + 0.5
        colour = c_buf[near] if c_buf is not None else None
        sc = ax.scatter(mm[near, 0], mm[near, 2], c=colour, s=6, cmap="viridis", vmin=0, vmax=1)
        ax.quiver(mm[near, 0], mm[near, 2], f0[near, 0], f0[near, 2], angles="xy", scale=40, width=0.002)
        ax.set_aspect("equal")
        ax.set_title("long-axis section (y ≈ 0): f0 (x, z part), colour c_buf")
        ax.set_xlabel("x [mm]")
        ax.set_ylabel("z [mm]")
        if colour is not None:
            fig.colorbar(sc, ax=ax, label="c_buf")
    fig.tight_layout()
    fig.savefig(Path(out) / "case.png", dpi=110)


if __name__ == "__main__":
    main(sys.argv[1])
