#!/usr/bin/env python3
"""How far the Land ellipsoid case's vertex frames, interpolated inside each cell the way
FibreField does where a case has no rule coordinates (common/fibre_field.cc: signed as the
nearest vertex's, then normalised), are from the benchmark's rule at the same points
(docs/mechanics.md, problem 3). One random point per cell; reports the mean and median angle, and the apical cap's.

    python3 tests/crosscheck/land_fibre_interpolation.py CASE_FOLDER
"""

import sys

import h5py
import meshio
import numpy as np


def land_fibre(x):
    """Land 2015 problem 3 [mm]: t from ρ²/r_s(t)² + z²/r_l(t)² = 1; the azimuth is v + π."""
    rho, z = np.hypot(x[:, 0], x[:, 1]), x[:, 2]
    lo, hi = np.zeros(len(x)), np.ones(len(x))
    for _ in range(60):
        t = 0.5 * (lo + hi)
        outside = rho**2 / (7 + 3 * t)**2 + z**2 / (17 + 3 * t)**2 > 1
        lo, hi = np.where(outside, t, lo), np.where(outside, hi, t)
    t = 0.5 * (lo + hi)
    a, c = 7 + 3 * t, 17 + 3 * t
    sin_u, cos_u, phi = -np.minimum(1, rho / a), np.clip(z / c, -1, 1), np.arctan2(x[:, 1], x[:, 0])
    e_u = np.stack([-a * cos_u * np.cos(phi), -a * cos_u * np.sin(phi), -c * sin_u], 1)
    e_u /= np.linalg.norm(e_u, axis=1)[:, None]
    e_v = np.stack([-np.sin(phi), np.cos(phi), 0 * phi], 1)
    alpha = np.deg2rad(90 - 180 * t)
    return np.cos(alpha)[:, None] * e_v + np.sin(alpha)[:, None] * e_u


def main(case):
    mesh = meshio.read(f"{case}/solid.msh")
    points = 1e3 * mesh.points
    cells = next(c.data for c in mesh.cells if c.type == "tetra")
    f0 = np.array(h5py.File(f"{case}/solid_fields.h5", "r")["f0"]).reshape(-1, 3)
    weights = np.random.default_rng(1).dirichlet([1, 1, 1, 1], size=len(cells))
    x = np.einsum("ck,ckd->cd", weights, points[cells])
    frames = f0[cells]
    nearest = frames[np.arange(len(cells)), weights.argmax(1)]
    sign = np.where(np.einsum("ckd,cd->ck", frames, nearest) < 0, -1.0, 1.0)
    f = np.einsum("ck,ckd->cd", weights * sign, frames)
    f /= np.linalg.norm(f, axis=1)[:, None]
    angle = np.degrees(np.arccos(np.clip(np.abs(np.einsum("cd,cd->c", f, land_fibre(x))), 0, 1)))
    cap = (np.hypot(x[:, 0], x[:, 1]) < 2.5) & (x[:, 2] < -15)
    print(f"{len(cells)} cells: angle to the rule mean {angle.mean():.1f} deg, median {np.median(angle):.1f}, "
          f"over 30 deg {100 * (angle > 30).mean():.0f} %")
    print(f"apical cap (rho < 2.5 mm, z < -15 mm), {cap.sum()} cells: mean {angle[cap].mean():.1f} deg, "
          f"over 30 deg {100 * (angle[cap] > 30).mean():.0f} %")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])
