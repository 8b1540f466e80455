#!/usr/bin/env python3
"""Work against precision of the fluid block (docs/fluid.md), three ladders:

- dfg: Schäfer-Turek 3D-1Z (configs/cfd_dfg_3d1z.prm) over mesh sizes, with both time schemes
  and both velocity preconditioners, and the semi-implicit scheme without the grad-div term:
  c_D, c_L and delta p against the reference values, GMRES iterations per Newton step, wall time.
- womersley: configs/cfd_womersley.prm over h (and over dt on one mesh): L2 and nodal velocity
  errors and the flow-rate error at t = 0.1 s, with the observed orders.
- speed: blood at the reference paper's dt = 0.2 ms on a pipe of 51 k vertices (full: about
  140 k), both schemes, on 1 and 2 ranks: core time per vertex and time step, and where it goes.
- backflow: blood's Womersley flow over one period with the backflow stabilisation off and on.

Writes output/bench/fluid_<ladder>.csv and fluid_dfg.png (c_D error against wall time).
Usage: bench_fluid.py [quick|full] [dfg|womersley|speed|backflow ...]; quick runs the coarser rungs
(about 15 minutes on two cores), full adds the finest."""

import csv
import json
import math
import re
import sys
import tempfile
from pathlib import Path

from bench_support import launch, timer

ROOT = Path(__file__).resolve().parent.parent
C_D, C_L, DELTA_P = 6.18533, 0.009401, 0.171007  # Braack & Richter 2006; Bayraktar et al. 2012
LADDERS = {
    "quick": {"dfg": [(0.08, 0.02), (0.06, 0.015), (0.04, 0.01)], "womersley_h": [0.0015, 0.001, 0.0007],
              "womersley_dt": [4e-3, 2e-3, 1e-3], "speed_h": 0.0004},
    "full": {"dfg": [(0.08, 0.02), (0.06, 0.015), (0.04, 0.01), (0.03, 0.008), (0.02, 0.006), (0.015, 0.005)], "womersley_h": [0.0015, 0.001, 0.0007, 0.0005],
             "womersley_dt": [4e-3, 2e-3, 1e-3, 5e-4], "speed_h": 0.00035},
}


def variant(config, name, root, case, h, replacements, h_obstacle=0):
    """A shipped scene and its preprocessing scene, redirected to a case of mesh size h (and
    obstacle mesh size, for the DFG channel) in root."""
    pre_config = re.search(r"set Preprocessing scene\s*=\s*(\S+)", (ROOT / "configs" / config).read_text()).group(1)
    builder = root / f"build_{case.name}.prm"
    text = (ROOT / pre_config).read_text()
    text = re.sub(r"set Case folder\s*=.*", f"set Case folder = {case}", text)
    text = re.sub(r"set Mesh size\s*=.*", f"set Mesh size = {h}", text)
    if h_obstacle:
        text = text.replace("subsection Geometry\n", f"subsection Geometry\n  set Obstacle mesh size = {h_obstacle}\n")
    builder.write_text(text)
    text = (ROOT / "configs" / config).read_text()
    text = re.sub(r"set Name\s*=.*", f"set Name = {name}", text)
    text = re.sub(r"set Folder\s*=.*", f"set Folder = {case}", text)
    text = re.sub(r"set Preprocessing scene\s*=.*", f"set Preprocessing scene = {builder}", text)
    for pattern, value in replacements:
        text, n = re.subn(pattern, value, text)
        if n == 0:
            text = text.replace("  subsection Fluid\n", f"  subsection Fluid\n    {value}\n")
    scene = root / f"{name}.prm"
    scene.write_text(text)
    return scene


def result(root, name):
    s = json.loads((root / name / "summary.json").read_text())
    log = root / name / "logs" / "mechanics_fsi_solver.log"
    s["wall_s"] = timer(log, "total")
    s["assembly_s"] = timer(log, "fluid assembly (residual + Jacobian)") + timer(log, "fluid assembly (residual)")
    s["solve_s"] = timer(log, "fluid linear solve")
    return s


DFG_RUNS = [("newton", "ilu", 1), ("newton", "amg", 1), ("semi-implicit", "ilu", 1), ("semi-implicit", "amg", 1),
            ("semi-implicit", "ilu", 0)]  # (time scheme, velocity preconditioner, grad-div scale)


def dfg(sizes, root):
    rows = []
    for h, h_obstacle in sizes:
        for scheme, velocity, grad_div in DFG_RUNS:
            name = f"dfg_h{h}_{h_obstacle}_{scheme}_{velocity}_graddiv{grad_div}"
            scene = variant("cfd_dfg_3d1z.prm", name, root, root / f"dfg_{h}_{h_obstacle}", h,
                            [(r"set Time scheme\s*=.*", f"set Time scheme = {scheme}"),
                             (r"set Velocity preconditioner\s*=.*", f"set Velocity preconditioner = {velocity}"),
                             (r"set Grad-div scale\s*=.*", f"set Grad-div scale = {grad_div}")],
                            h_obstacle)
            if not launch(scene, root):
                continue
            s = result(root, name)
            row = {"h_m": h, "h_obstacle_m": h_obstacle, "scheme": scheme, "velocity_pc": velocity,
                   "grad_div_scale": grad_div, "vertices": int(s["fluid_vertices"]),
                   "c_D": s["c_D"], "c_D_error_percent": 100 * abs(s["c_D"] - C_D) / C_D, "c_L": s["c_L"],
                   "c_L_error_percent": 100 * abs(s["c_L"] - C_L) / C_L, "delta_p_Pa": s["delta_p_Pa"],
                   "delta_p_error_percent": 100 * abs(s["delta_p_Pa"] - DELTA_P) / DELTA_P,
                   "newton_per_step": s["newton_iterations_per_step"],
                   "gmres_per_newton": s["gmres_iterations_per_newton"], "wall_s": s["wall_s"],
                   "assembly_s": s["assembly_s"], "solve_s": s["solve_s"]}
            rows.append(row)
            print(" ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in row.items()),
                  flush=True)
    return rows


def womersley(hs, dts, root):
    rows = []
    runs = [(h, 2e-3) for h in hs] + [(hs[1], dt) for dt in dts if dt != 2e-3]
    for h, dt in runs:
        name = f"womersley_h{h}_dt{dt}"
        scene = variant("cfd_womersley.prm", name, root, root / f"pipe_{h}", h,
                        [(r"set Time step\s*=.*", f"set Time step = {dt}")])
        if not launch(scene, root):
            continue
        s = result(root, name)
        Q, Qe = -s["Q_12_m3_per_s"], s["Q_exact_m3_per_s"]
        rows.append({"h_m": h, "dt_s": dt, "vertices": int(s["fluid_vertices"]),
                     "L2_error": s["velocity_error_L2"], "max_error_m_per_s": s["velocity_error_max_m_per_s"],
                     "Q_error_percent": 100 * abs(Q - Qe) / abs(Qe), "wall_s": s["wall_s"]})
        print(rows[-1], flush=True)
    for key, ladder in (("h_m", [r for r in rows if r["dt_s"] == 2e-3]),
                        ("dt_s", [r for r in rows if r["h_m"] == hs[1]])):
        ladder.sort(key=lambda r: -r[key])
        for a, b in zip(ladder, ladder[1:]):
            b[f"order_in_{key[:-2]}"] = math.log(a["L2_error"] / b["L2_error"]) / math.log(a[key] / b[key])
    return rows


def speed(h, root):
    rows = []
    for scheme in ("semi-implicit", "newton"):
        for ranks in (1, 2):
            name = f"speed_{scheme}_{ranks}"
            scene = variant("cfd_womersley.prm", name, root, root / f"pipe_{h}", h,
                            [(r"set Time step\s*=.*", "set Time step = 2e-4"), (r"set End time\s*=.*", "set End time = 2e-3"),
                             (r"set Viscosity\s*=.*", "set Viscosity = 3.5e-3"),
                             (r"set Participants\s*=.*", f"set Participants = mechanics:{ranks}"),
                             (r"set Time scheme\s*=.*", f"set Time scheme = {scheme}"),
                             (r"set Output every\s*=.*", "set Output every = 1000")])
            if not launch(scene, root):
                continue
            s = result(root, name)
            steps, n = s["time_steps"], s["fluid_vertices"]
            step_s = s["assembly_s"] + s["solve_s"]
            rows.append({"scheme": scheme, "ranks": ranks, "vertices": int(n), "steps": int(steps),
                         "newton_per_step": s["newton_iterations_per_step"],
                         "gmres_per_newton": s["gmres_iterations_per_newton"],
                         "assembly_s": s["assembly_s"], "solve_s": s["solve_s"], "wall_s": s["wall_s"],
                         "core_us_per_vertex_step": 1e6 * ranks * step_s / (n * steps)})
            print(rows[-1], flush=True)
    return rows


def backflow(h, root):
    """Blood's Womersley flow (alpha 7.7) over one period, whose near-wall flow reverses at both
    sections, with and without the backflow stabilisation."""
    rows = []
    for beta in (0, 1):
        name = f"backflow_beta{beta}"
        scene = variant("cfd_womersley.prm", name, root, root / f"pipe_{h}", h,
                        [(r"set Viscosity\s*=.*", "set Viscosity = 3.5e-3"), (r"set End time\s*=.*", "set End time = 0.8"),
                         (r"set Backflow beta\s*=.*", f"set Backflow beta = {beta}")])
        completed = launch(scene, root)
        row = {"beta": beta, "h_m": h, "completed": completed}
        if completed:
            s = result(root, name)
            row.update({"vertices": int(s["fluid_vertices"]),
                        "max_error_over_period_m_per_s": s["velocity_error_max_over_run_m_per_s"],
                        "L2_error_max_over_period": s["velocity_error_L2_max_over_run"],
                        "newton_per_step": s["newton_iterations_per_step"], "wall_s": s["wall_s"]})
        rows.append(row)
        print(row, flush=True)
    return rows


def write(rows, path):
    if not rows:
        return
    keys = []
    for r in rows:
        keys += [k for k in r if k not in keys]
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=keys)
        writer.writeheader()
        writer.writerows(rows)
    print(f"written {path}")


def plot_dfg(rows, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7, 5))
    for k, (scheme, velocity, grad_div) in enumerate(DFG_RUNS):
        points = [r for r in rows if (r["scheme"], r["velocity_pc"], r["grad_div_scale"]) == (scheme, velocity, grad_div)]
        ax.loglog([r["wall_s"] for r in points], [r["c_D_error_percent"] for r in points], "os^vD"[k] + "-",
                  label=f"{scheme}, {velocity} on F" + ("" if grad_div else ", no grad-div"))
        for r in points:
            ax.annotate(f"{r['vertices'] // 1000} k", (r["wall_s"], r["c_D_error_percent"]), fontsize=7,
                        xytext=(4, 2), textcoords="offset points")
    ax.axhline(1, color="grey", lw=0.8, ls="--", label="1 % (pass)")
    ax.set_xlabel("mechanics_fsi_solver wall time [s] (2 ranks)")
    ax.set_ylabel("|c_D - 6.18533| / 6.18533 [%]")
    ax.set_title("DFG 3D-1Z: drag error against cost")
    ax.legend()
    ax.grid(alpha=0.3, which="both")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    print(f"written {path}")


def main():
    mode = sys.argv[1] if len(sys.argv) > 1 else "quick"
    ladder = LADDERS[mode]
    which = sys.argv[2:] or ["dfg", "womersley", "speed", "backflow"]
    out = ROOT / "output" / "bench"
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        if "dfg" in which:
            rows = dfg(ladder["dfg"], root)
            write(rows, out / "fluid_dfg.csv")
            if rows:
                plot_dfg(rows, out / "fluid_dfg.png")
        if "womersley" in which:
            write(womersley(ladder["womersley_h"], ladder["womersley_dt"], root), out / "fluid_womersley.csv")
        if "speed" in which:
            write(speed(ladder["speed_h"], root), out / "fluid_speed.csv")
        if "backflow" in which:
            write(backflow(0.001, root), out / "fluid_backflow.csv")


if __name__ == "__main__":
    main()
