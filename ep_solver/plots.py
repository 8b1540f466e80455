#!/usr/bin/env python3
"""PNG maps of an ep_solver run: activation time, repolarisation time and APD at every node,
seen along the two longest extents of the tissue. Usage: plots.py OUTPUT_DIR"""

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def main(out):
    parts = sorted((Path(out) / "maps").glob("maps.*.csv"))
    if not parts:
        return  # a single-cell run has no maps
    data = np.vstack([np.atleast_2d(np.loadtxt(p, delimiter=",", skiprows=1)) for p in parts])
    xyz, activation, repolarisation = 1e3 * data[:, :3], data[:, 3], data[:, 4]
    apd = repolarisation - activation
    extent = xyz.max(axis=0) - xyz.min(axis=0)
    a, b = sorted(np.argsort(extent)[-2:])
    names = "xyz"
    # Draw far nodes first so the near half of the view stays visible.
    depth = 3 - a - b
    order = np.argsort(xyz[:, depth])
    fig, axes = plt.subplots(1, 3, figsize=(15, 5))
    for ax, values, title in zip(axes, (activation, repolarisation, apd),
                                 ("activation time [ms]", "repolarisation time [ms]", "APD [ms]")):
        ok = np.isfinite(values[order])
        sc = ax.scatter(xyz[order, a][ok], xyz[order, b][ok], c=values[order][ok], s=4, cmap="turbo")
        ax.set_aspect("equal")
        ax.set_xlabel(f"{names[a]} [mm]")
        ax.set_ylabel(f"{names[b]} [mm]")
        ax.set_title(title)
        fig.colorbar(sc, ax=ax, shrink=0.8)
    fig.tight_layout()
    fig.savefig(Path(out) / "activation_maps.png", dpi=110)


if __name__ == "__main__":
    main(sys.argv[1])
