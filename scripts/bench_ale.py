#!/usr/bin/env python3
"""The ALE stress tests (docs/ale.md).

The left heart: configs/ale_stress.prm (every lifting against the LV ejection fraction, until
each fails) on the idealised left heart at its default mesh size (5 mm) and at 2.5 mm (full:
also 1.5 mm), and the nonlinear lifting once more with its AMG hierarchy kept across steps
(Preconditioner rebuild = stale) and once from the last step's solution instead of the
extrapolated guess. Writes output/bench/ale_left_heart.csv.

The pipe: each lifting against three wall motions of the pipe of configs/ale_pipe_stress.prm,
whose amplitude is the time t (0 to 1), until an element inverts or a solve fails:

- contraction: the wall moves towards the axis by t R sin(pi z / L) (the middle closes at t = 1);
- twist: the wall turns about the axis by t pi sin(pi z / L);
- shear: the middle of the wall moves sideways by 2 t R sin(pi z / L).

For each (lifting, motion): the largest amplitude reached without inversion, the worst quality
and min det F at amplitude 0.5, the volume change there (the contraction's "ejection"), Newton
and Krylov iterations per step and the time per step. Writes output/bench/ale_stress.csv.
Usage: bench_ale.py [quick|full]; full runs on the pipe of mesh size 0.7 mm instead of 1.5 mm."""

import csv
import json
import re
import sys
import tempfile
from pathlib import Path

from bench_support import ROOT, launch

MOTIONS = {
    "contraction": "-t*x*sin(62.83185307*z); -t*y*sin(62.83185307*z); 0",
    "twist": "x*(cos(3.14159265*t*sin(62.83185307*z)) - 1) - y*sin(3.14159265*t*sin(62.83185307*z)); "
             "x*sin(3.14159265*t*sin(62.83185307*z)) + y*(cos(3.14159265*t*sin(62.83185307*z)) - 1); 0",
    "shear": "0.01*t*sin(62.83185307*z); 0; 0",
}
LIFTINGS = [("nonlinear", 0, "total"), ("harmonic", 0, "total"), ("harmonic", 1, "total"),
            ("harmonic", 0, "incremental"), ("harmonic", 1, "incremental"), ("linear elastic", 0, "total"),
            ("linear elastic", 1, "total")]
# The left heart's variants beyond the scene's own list of liftings.
SOLVER_VARIANTS = {"": "", "nonlinear, stale AMG": "set Preconditioner rebuild = stale",
                   "nonlinear, last step's guess": "set Initial guess = last step"}


def scene(root, name, motion, lifting, chi, formulation, h):
    text = (ROOT / "configs" / "ale_pipe_stress.prm").read_text()
    text = re.sub(r"set Name\s*=.*", f"set Name = {name}", text)
    text = re.sub(r"set Lifting\s*=.*", f"set Lifting = {lifting}\n  set Stiffening exponent = {chi}\n"
                                        f"  set Formulation = {formulation}", text)
    text = re.sub(r"set Boundary displacement\s*=.*", f"set Boundary displacement = {MOTIONS[motion]}", text)
    text = re.sub(r"set Output every\s*=.*", "set Output every = 1000", text)
    if h:
        builder = root / "build_pipe.prm"
        pre = (ROOT / "configs" / "preprocess_womersley_pipe.prm").read_text()
        pre = re.sub(r"set Case folder\s*=.*", f"set Case folder = {root / 'pipe'}", pre)
        builder.write_text(re.sub(r"set Mesh size\s*=.*", f"set Mesh size = {h}", pre))
        text = re.sub(r"set Folder\s*=.*", f"set Folder = {root / 'pipe'}", text)
        text = re.sub(r"set Preprocessing scene\s*=.*", f"set Preprocessing scene = {builder}", text)
    path = root / f"{name}.prm"
    path.write_text(text)
    return path


def analyse(root, name):
    rows = list(csv.DictReader(open(root / name / "ale.csv")))
    values = [{k.split(" ")[0]: float(v) for k, v in r.items()} for r in rows]
    reached = values[-1]["t"] if values else 0.0
    half = min(values, key=lambda r: abs(r["t"] - 0.5)) if values else None
    steps = max(len(values), 1)
    step_s = sum(r["step_seconds"] for r in values) / steps
    return {"reached_amplitude": reached,
            "worst_quality_at_0.5": half["worst_quality"] if half and half["t"] == 0.5 else float("nan"),
            "min_det_F_at_0.5": half["min_det_F"] if half and half["t"] == 0.5 else float("nan"),
            "volume_change_at_0.5": half["volume_change"] if half and half["t"] == 0.5 else float("nan"),
            "newton_per_step": sum(r["newton_iterations"] for r in values) / steps,
            "krylov_per_step": sum(r["krylov_iterations"] for r in values) / steps,
            "solve_ms_per_step": 1e3 * step_s}


def left_heart_scene(root, h, variant):
    """configs/ale_stress.prm on a left heart of mesh size h, with a solver variant."""
    name = f"left_heart_{h * 1e3:g}mm" + ("_" + re.sub(r"\W+", "_", variant) if variant else "")
    case = root / f"left_heart_{h * 1e3:g}mm"
    builder = root / f"build_left_heart_{h * 1e3:g}mm.prm"
    pre = (ROOT / "configs" / "preprocess_left_heart.prm").read_text()
    pre = re.sub(r"set Case folder\s*=.*", f"set Case folder = {case}", pre)
    builder.write_text(re.sub(r"set Mesh size\s*=.*", f"set Mesh size = {h}", pre))
    text = (ROOT / "configs" / "ale_stress.prm").read_text()
    text = re.sub(r"set Name\s*=.*", f"set Name = {name}", text)
    text = re.sub(r"set Folder\s*=.*", f"set Folder = {case}", text)
    text = re.sub(r"set Preprocessing scene\s*=.*", f"set Preprocessing scene = {builder}", text)
    text = re.sub(r"set Output every\s*=.*", "set Output every = 1000", text)
    if variant:
        text = re.sub(r"set Compare liftings\s*=.*", f"set Compare liftings = nonlinear\n  {SOLVER_VARIANTS[variant]}", text)
    path = root / f"{name}.prm"
    path.write_text(text)
    return name, path


def left_heart(root, sizes):
    rows = []
    for h in sizes:
        for variant in SOLVER_VARIANTS:
            name, path = left_heart_scene(root, h, variant)
            launch(path, root)
            vertices = json.loads((root / name / "summary.json").read_text())["ale_vertices"]
            with open(root / name / "liftings.csv") as f:
                for row in csv.DictReader(f):
                    row = {"mesh_size_mm": h * 1e3, "vertices": vertices,
                           "lifting": variant or row.pop("lifting"), **{k: float(v) for k, v in row.items() if k != "lifting"}}
                    row["us_per_vertex_step"] = 1e3 * row["ms_per_step"] / vertices
                    rows.append(row)
                    print(" ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in row.items()),
                          flush=True)
    return rows


def write(rows, path):
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    print(f"written {path}")


def main():
    full = len(sys.argv) > 1 and sys.argv[1] == "full"
    out = ROOT / "output" / "bench"
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        write(left_heart(root, [0.005, 0.0025] + ([0.0015] if full else [])),
              out / f"ale_left_heart{'_full' if full else ''}.csv")
        rows = []
        for motion in MOTIONS:
            for lifting, chi, formulation in LIFTINGS:
                name = f"ale_{motion}_{lifting.replace(' ', '_')}{chi}_{formulation}"
                launch(scene(root, name, motion, lifting, chi, formulation, 0.0007 if full else 0), root)
                row = {"motion": motion, "lifting": lifting, "stiffening": chi, "formulation": formulation,
                       **analyse(root, name)}
                rows.append(row)
                print(" ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in row.items()),
                      flush=True)
        write(rows, out / f"ale_stress{'_full' if full else ''}.csv")


if __name__ == "__main__":
    main()
