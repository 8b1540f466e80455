#!/usr/bin/env python3
"""Land et al. 2015 problem 2 work-precision ladder: builds the Land ellipsoid at several mesh
sizes, inflates it with configs/mechanics_land_p2.prm in P1 and P2, and writes
output/bench/mechanics.csv and mechanics.png (|endocardial apex z - reference| against wall
time). The reference is the P2 run on the finest mesh of the ladder. Each row also has the
Newton iterations, the GMRES iterations per Newton step, and the assembly and linear-solve
times from the program's timer table. Usage: bench_mechanics.py [quick|full]; quick takes about
ten minutes on two cores, full adds finer meshes."""

import csv
import json
import sys
import tempfile
from pathlib import Path

from bench_support import launch, scene_with, timer

ROOT = Path(__file__).resolve().parent.parent
# P1 at 0.8 mm has 7 493 vertices: the size of the speed target (30 s).
LADDERS = {
    "quick": [(1, 1.5), (1, 1.2), (1, 1.0), (1, 0.8), (2, 2.0), (2, 1.5), (2, 1.2), (2, 1.0)],
    "full": [(1, 2.0), (1, 1.5), (1, 1.2), (1, 1.0), (1, 0.8), (1, 0.7), (2, 2.0), (2, 1.5), (2, 1.2), (2, 1.0),
             (2, 0.9)],
}


def run(degree, h, root):
    case = root / f"case_h{h}"
    builder = root / f"build_h{h}.prm"
    builder.write_text("subsection Scene\n  set Name = build\n  set Participants = preprocess:2\nend\n"
                       f"subsection Geometry\n  set Case = land ellipsoid\n  set Case folder = {case}\n"
                       f"  set Mesh size = {h * 1e-3}\nend\n")
    name = f"land_p2_P{degree}_h{h}"
    # The midline runs 0.1 mm inside the wall, outside the faceted surface of coarse meshes.
    text = scene_with(ROOT / "configs" / "mechanics_land_p2.prm",
                      {"Name": name, "Folder": case, "Preprocessing scene": builder, "Element degree": degree,
                       "Land ellipsoid midline": "false"})
    scene = root / f"{name}.prm"
    scene.write_text(text)
    if not launch(scene, root):  # builds the case folder first; the solver's own time is in its log
        return None
    s = json.loads((root / name / "summary.json").read_text())
    log = root / name / "logs" / "mechanics_fsi_solver.log"
    return {"degree": degree, "h_mm": h, "vertices": int(s["vertices"]), "dofs": int(s["dofs"]),
            "endo_apex_z_mm": s["endo_apex_z_mm"], "epi_apex_z_mm": s["epi_apex_z_mm"],
            "load_steps": int(s["load_steps"]), "newton_iterations": int(s["newton_iterations"]),
            "gmres_per_newton": s["gmres_iterations_per_newton"],
            "assembly_s": timer(log, "assembly (residual + tangent)"), "linear_solve_s": timer(log, "linear solve"),
            "wall_s": timer(log, "total")}


def main():
    ladder = LADDERS[sys.argv[1] if len(sys.argv) > 1 else "quick"]
    out = ROOT / "output" / "bench"
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for degree, h in ladder:
            r = run(degree, h, Path(tmp))
            if r is None:
                continue
            rows.append(r)
            print(f"P{degree} h {h} mm: {r['vertices']} vertices, {r['dofs']} DoFs, endo apex z "
                  f"{r['endo_apex_z_mm']:.3f} mm, {r['newton_iterations']} Newton, {r['wall_s']:.1f} s "
                  f"(assembly {r['assembly_s']:.1f} s, solve {r['linear_solve_s']:.1f} s)", flush=True)
    reference = min((r for r in rows if r["degree"] == 2), key=lambda r: r["h_mm"])
    for r in rows:
        r["endo_apex_error_mm"] = abs(r["endo_apex_z_mm"] - reference["endo_apex_z_mm"])
    with open(out / "mechanics.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7, 5))
    for degree in (1, 2):
        points = [r for r in rows if r["degree"] == degree and r is not reference]
        ax.loglog([r["wall_s"] for r in points], [max(r["endo_apex_error_mm"], 1e-3) for r in points],
                  "o-" if degree == 1 else "s-", color=f"C{degree}", label=f"P{degree}")
        for r in points:
            ax.annotate(f"{r['h_mm']} mm", (r["wall_s"], max(r["endo_apex_error_mm"], 1e-3)), fontsize=7,
                        xytext=(4, 2), textcoords="offset points")
    ax.axvline(30, color="grey", lw=0.8, ls="--", label="30 s")
    ax.set_xlabel("mechanics_fsi_solver wall time [s] (2 ranks)")
    ax.set_ylabel(f"|endocardial apex z - P2 {reference['h_mm']} mm| [mm]")
    ax.set_title("Land problem 2: apex position against cost")
    ax.legend()
    ax.grid(alpha=0.3, which="both")
    fig.tight_layout()
    fig.savefig(out / "mechanics.png", dpi=120)
    print(f"written {out / 'mechanics.csv'} and {out / 'mechanics.png'}")


if __name__ == "__main__":
    main()
