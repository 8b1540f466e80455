#!/usr/bin/env python3
"""Niederer 2011 work-precision ladder: runs configs/ep_niederer.prm over element degree, mesh
size and time step, and writes output/bench/ep.csv and ep.png (|P8 - P8_reference| against wall
time). The reference is P1 at dx 0.1 mm and dt 0.005 ms (the benchmark's finest) when the ladder
has it, else its finest run.
Usage: bench_ep.py [quick|full]; quick takes a few minutes on two cores. full is the benchmark's
ladder that fits this machine (about 2 h on two cores, the dx 0.1 mm runs most of it): P1 at dx
0.5, 0.2 and 0.1 mm down to dt 0.005 ms, P2 at dx 0.5 and 0.2 mm; P2 at dx 0.1 mm (3.5 M nodes)
does not fit. The runs end at 50 ms, after P8 has activated."""

import csv
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
END_TIME_S = 0.05
LADDERS = {
    "quick": [(1, 0.5, 0.05), (1, 0.5, 0.025), (1, 0.25, 0.05), (1, 0.25, 0.025),
              (2, 0.5, 0.05), (2, 0.5, 0.025)],
    "full": [(1, 0.5, 0.05), (1, 0.2, 0.05), (1, 0.2, 0.01), (1, 0.2, 0.005), (1, 0.1, 0.01),
             (1, 0.1, 0.005), (2, 0.5, 0.05), (2, 0.5, 0.01), (2, 0.2, 0.01)],
}


def run(degree, dx, dt, root):
    text = (ROOT / "configs" / "ep_niederer.prm").read_text()
    name = f"niederer_p{degree}_dx{dx}_dt{dt}"
    text = re.sub(r"set Name\s*=.*", f"set Name = {name}", text)
    text = re.sub(r"set Element degree\s*=.*", f"set Element degree = {degree}", text)
    text = re.sub(r"set Mesh size\s*=.*", f"set Mesh size = {dx * 1e-3}", text)
    text = re.sub(r"set Time step\s*=.*", f"set Time step = {dt * 1e-3}", text)
    text = re.sub(r"set End time\s*=.*", f"set End time = {END_TIME_S}", text)
    text = text.replace("subsection Electrophysiology", "subsection Electrophysiology\n  set Field output = false", 1)
    scene = root / f"{name}.prm"
    scene.write_text(text)
    env = dict(os.environ, HEART_OUTPUT_ROOT=str(root))
    start = time.monotonic()
    subprocess.run([sys.executable, str(ROOT / "scripts" / "launcher.py"), "run", str(scene)],
                   env=env, check=True, capture_output=True)
    wall = time.monotonic() - start
    s = json.loads((root / name / "summary.json").read_text())
    return {"degree": degree, "dx_mm": dx, "dt_ms": dt, "nodes": int(s["nodes"]),
            "steps": round(END_TIME_S / (dt * 1e-3)), "ranks": int(s["ranks"]), "P8_ms": s["activation_time_P8_ms"],
            "P9_ms": s["activation_time_P9_ms"], "wall_s": wall}


def main():
    ladder = LADDERS[sys.argv[1] if len(sys.argv) > 1 else "quick"]
    out = ROOT / "output" / "bench"
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for degree, dx, dt in ladder:
            rows.append(run(degree, dx, dt, Path(tmp)))
            r = rows[-1]
            print(f"P{degree} dx {dx} mm dt {dt} ms: {r['nodes']} nodes, P8 {r['P8_ms']:.3f} ms, "
                  f"{r['wall_s']:.1f} s", flush=True)
    report(rows, out)


def report(rows, out):
    """ep.csv and ep.png of a ladder's rows."""
    reference = next((r for r in rows if (r["degree"], r["dx_mm"], r["dt_ms"]) == (1, 0.1, 0.005)),
                     min(rows, key=lambda r: (r["dx_mm"] / r["degree"], r["dt_ms"], -r["degree"])))
    for r in rows:
        r["P8_error_ms"] = abs(r["P8_ms"] - reference["P8_ms"])
    with open(out / "ep.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7, 5))
    # The work (nodes x steps), not the wall time: it does not depend on what else the machine
    # runs, and a P1 node-step costs about 1 us of one core here (docs/ep.md).
    for degree, marker in ((1, "o"), (2, "s")):
        for r in (r for r in rows if r["degree"] == degree and r is not reference):
            work = r["nodes"] * r["steps"]
            ax.loglog(work, max(r["P8_error_ms"], 1e-3), marker, color=f"C{degree}", label=f"P{degree}")
            ax.annotate(f"P{degree} {r['dx_mm']}/{r['dt_ms']}", (work, max(r["P8_error_ms"], 1e-3)),
                        fontsize=7, xytext=(4, 2), textcoords="offset points")
    ax.axhline(1.0, color="grey", lw=0.8, ls="--", label="1 ms")
    handles, labels = ax.get_legend_handles_labels()
    unique = dict(zip(labels, handles))
    ax.legend(unique.values(), unique.keys())
    ax.set_xlabel("work: nodes x time steps (dx [mm] / dt [ms] annotated)")
    ax.set_ylabel(f"|P8 - P8 of P{reference['degree']} {reference['dx_mm']} mm / {reference['dt_ms']} ms| [ms]")
    ax.set_title("Niederer slab: activation time at P8 against work")
    ax.grid(alpha=0.3, which="both")
    fig.tight_layout()
    fig.savefig(out / "ep.png", dpi=120)
    print(f"written {out / 'ep.csv'} and {out / 'ep.png'}")


if __name__ == "__main__":
    main()
