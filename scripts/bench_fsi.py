#!/usr/bin/env python3
"""The elastic tube of the monolithic FSI (docs/fsi.md): configs/fsi_tube.prm on three meshes,
for density ratios rho_s/rho_f of 0.1, 1 and 10, with each block preconditioner, and on one and
two mechanics ranks. For each run: the wave speed against Moens-Korteweg and the thick wall's
(Lamé) speed, the first station's peak displacement, Newton iterations per step, GMRES
iterations per Newton step, the volume balance, the time per step and its split, and the core
time per (fluid + solid) vertex and step. Writes output/bench/fsi_tube.csv.
Usage: bench_fsi.py [quick|full]; quick skips the finest mesh."""

import csv
import json
import math
import re
import sys
import tempfile
from pathlib import Path

from bench_support import ROOT, launch, timer

MESHES = {"coarse": 0.0014, "medium": 0.001, "fine": 0.0007}
SECTIONS = {"fluid_assembly_s": ("mechanics_fsi_solver", "fluid assembly (residual + Jacobian)"),
            "solid_assembly_s": ("mechanics_fsi_solver", "assembly (residual + tangent)"),
            "linear_solve_s": ("mechanics_fsi_solver", "fsi linear solve"),
            "output_s": ("mechanics_fsi_solver", "output"),
            "ale_solve_s": ("ale_solver", "ale linear solve"),
            "total_s": ("mechanics_fsi_solver", "total")}


def builder(root, mesh, h):
    text = (ROOT / "configs" / "preprocess_fsi_tube.prm").read_text()
    text = re.sub(r"set Name\s*=.*", f"set Name = build_{mesh}", text)
    text = re.sub(r"set Case folder\s*=.*", f"set Case folder = {root / mesh}", text)
    text = re.sub(r"set Mesh size\s*=.*", f"set Mesh size = {h}", text)
    path = root / f"build_{mesh}.prm"
    path.write_text(text)
    return path


def scene(root, name, mesh, density=1200, preconditioner="lower triangular", ranks=2):
    text = (ROOT / "configs" / "fsi_tube.prm").read_text()
    text = re.sub(r"set Name\s*=.*", f"set Name = {name}", text)
    text = re.sub(r"set Folder\s*=.*", f"set Folder = {root / mesh}", text)
    text = re.sub(r"set Preprocessing scene\s*=.*", f"set Preprocessing scene = {root / ('build_' + mesh + '.prm')}", text)
    text = re.sub(r"set Participants\s*=.*", f"set Participants = mechanics:{ranks}, ale:1", text)
    text = re.sub(r"set Output every\s*=.*", "set Output every = 1000", text)
    text = re.sub(r"(  set Density\s*=).*", rf"\g<1> {density}", text, count=1)
    text = re.sub(r"(subsection FSI)", rf"\1\n    set Block preconditioner = {preconditioner}", text)
    path = root / f"{name}.prm"
    path.write_text(text)
    return path


def lame_speed(r_i=0.005, r_o=0.006, E=3e5, nu=0.3, rho=1000):
    """The long-wave speed of a thick tube in plane strain: c² = r_i / (2 rho dr_i/dp) (Lamé)."""
    compliance = (1 + nu) * r_i / E * ((1 - 2 * nu) * r_i ** 2 + r_o ** 2) / (r_o ** 2 - r_i ** 2)
    return math.sqrt(r_i / (2 * rho * compliance))


def main(level):
    out = ROOT / "output" / "bench"
    out.mkdir(parents=True, exist_ok=True)
    meshes = {k: v for k, v in MESHES.items() if level == "full" or k != "fine"}
    runs = [(f"{m} rho_s 1200", m, {}) for m in meshes]
    runs += [(f"medium rho_s/rho_f {r}", "medium", {"density": 1000 * r}) for r in (0.1, 1, 10)]
    runs += [(f"medium {p}", "medium", {"preconditioner": p}) for p in ("solid first", "symmetric", "diagonal")]
    runs += [("medium 1 rank", "medium", {"ranks": 1})]
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        for mesh, h in meshes.items():
            launch(builder(root, mesh, h), root)
        for label, mesh, options in runs:
            name = re.sub(r"\W+", "_", label).strip("_")
            ok = launch(scene(root, name, mesh, **options), root)
            row = {"run": label, "h_mm": 1e3 * meshes[mesh], "converged": ok}
            summary = root / name / "summary.json"
            if ok and summary.exists():
                s = json.loads(summary.read_text())
                vertices = s["fluid_vertices"] + s["solid_vertices"]
                ranks = options.get("ranks", 2)
                row.update({"fluid_vertices": s["fluid_vertices"], "solid_vertices": s["solid_vertices"],
                            "wave_speed_m_s": s.get("wave_speed_m_s", float("nan")),
                            "moens_korteweg_m_s": s["moens_korteweg_m_s"], "lame_m_s": lame_speed(),
                            "peak_radial_5mm_um": s.get("peak_radial_0_um", float("nan")),
                            "newton_per_step": s["newton_iterations_per_step"],
                            "gmres_per_newton": s["gmres_iterations_per_newton"],
                            "volume_balance_relative": s["volume_balance_relative"]})
                for key, (program, section) in SECTIONS.items():
                    row[key] = timer(root / name / "logs" / f"{program}.log", section)
                row["core_us_per_vertex_step"] = 1e6 * ranks * row["total_s"] / (s["time_steps"] * vertices)
            results.append(row)
            print(" ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in row.items()), flush=True)
    fields = list(dict.fromkeys(k for r in results for k in r))
    path = out / "fsi_tube.csv"
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=fields)
        writer.writeheader()
        writer.writerows(results)
    print(f"written {path}")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "quick")
