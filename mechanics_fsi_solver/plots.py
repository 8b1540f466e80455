#!/usr/bin/env python3
"""PNG of a mechanics_fsi_solver run: the reference and deformed midlines of the Land et al.
2015 ellipsoid (problems 2 and 3), when the run wrote midline.csv. Usage: plots.py OUTPUT_DIR"""

import csv
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main(out):
    path = Path(out) / "midline.csv"
    if not path.exists():
        return
    rows = list(csv.DictReader(path.open()))
    fig, ax = plt.subplots(figsize=(5, 7))
    for surface, colour in (("endo", "tab:red"), ("epi", "tab:blue")):
        pts = [r for r in rows if r["surface"] == surface]
        ax.plot([1e3 * float(r["x0 [m]"]) for r in pts], [1e3 * float(r["z0 [m]"]) for r in pts], "--",
                color=colour, label=f"{surface}, reference")
        ax.plot([1e3 * float(r["x [m]"]) for r in pts], [1e3 * float(r["z [m]"]) for r in pts], "-",
                color=colour, label=f"{surface}, deformed")
    ax.set_aspect("equal")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("z [mm]")
    ax.set_title("Land et al. 2015 midline (y = 0)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(Path(out) / "midline.png", dpi=110)


if __name__ == "__main__":
    main(sys.argv[1])
