#!/usr/bin/env python3
"""PNGs of a mechanics_fsi_solver run: the reference and deformed midlines of the Land et al.
2015 ellipsoid (problems 2 and 3), when the run wrote midline.csv; the fluid's traces (section
flow rates and pressures, drag and lift, velocity errors, Newton iterations), when it wrote
fluid.csv, with the valves' opening coefficients and their events (valve_events.csv) when it has
valves; the pressure wave of a monolithic FSI run, when it wrote fsi.csv (the wall's radial
displacement at the stations over time, its space-time map, the axis pressure at a few times,
the arrival times against the measured and Moens-Korteweg speeds); the left heart's PV loops and
traces, when fsi.csv has its chambers' volumes, and the total blood volume of the 3D fluid and the
0D circulation (blood_volume.csv) when both ran. Usage: plots.py OUTPUT_DIR"""

import csv
import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def valve_events(out):
    path = Path(out) / "valve_events.csv"
    return list(csv.DictReader(path.open())) if path.exists() else []


def mark_valve_events(ax, events):
    """Openings dashed, closings dotted."""
    for e in events:
        ax.axvline(float(e["t [s]"]), color="grey" if e["event"] == "opens" else "black", lw=0.6,
                   ls="--" if e["event"] == "opens" else ":")


def fluid_traces(out):
    path = Path(out) / "fluid.csv"
    if not path.exists():
        return
    reader = csv.reader(path.open())
    header = next(reader)
    rows = [[float(x) for x in row] for row in reader]
    if not rows:
        return
    column = {name.split(" [")[0]: k for k, name in enumerate(header)}
    t = [r[0] for r in rows]
    panels = [("flow rate [mL/s]", [n for n in column if n.startswith("Q_")], 1e6),
              ("pressure [Pa]", [n for n in column if n.startswith("p_")], 1),
              ("valve opening", [n for n in column if n.startswith("c_") and n not in ("c_D", "c_L")], 1),
              ("force coefficients", [n for n in ("c_D", "c_L") if n in column], 1),
              ("L2 velocity error", [n for n in ("velocity_error_L2",) if n in column], 1),
              ("largest nodal error [m/s]", [n for n in ("velocity_error_max",) if n in column], 1),
              ("Newton iterations", ["newton_iterations"], 1)]
    panels = [p for p in panels if p[1]]
    events = valve_events(out)
    fig, axes = plt.subplots(len(panels), 1, figsize=(7, 2.2 * len(panels)), sharex=True)
    for ax, (label, names, scale) in zip(axes, panels):
        for name in names:
            ax.plot(t, [scale * r[column[name]] for r in rows], label=name)
        mark_valve_events(ax, events)
        ax.set_ylabel(label)
        if "error" in label:
            ax.set_yscale("log")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncol=3)
    axes[-1].set_xlabel("t [s]")
    axes[0].set_title("fluid: sections (outward flow > 0), valves (-- opens, : closes), errors")
    fig.tight_layout()
    fig.savefig(Path(out) / "fluid_traces.png", dpi=110)


def fsi_series(out):
    """fsi.csv's column names (without units) and rows, or None without rows."""
    path = Path(out) / "fsi.csv"
    if not path.exists():
        return None
    reader = csv.reader(path.open())
    header = [name.split(" [")[0] for name in next(reader)]
    rows = [[float(x) for x in row] for row in reader]
    return (header, rows) if rows else None


def fsi_wave(out):
    series = fsi_series(out)
    if series is None:
        return
    header, rows = series
    t = [1e3 * r[0] for r in rows]
    wall = [(float(n[3:-2]), k) for k, n in enumerate(header) if n.startswith("dr_")]
    # The stations' columns name their z (p_10mm); p_in, p_LV are the sections and chambers.
    axis = [(float(n[2:-2]), k) for k, n in enumerate(header) if n.startswith("p_") and n.endswith("mm")]
    if not wall:
        return
    summary = json.loads((Path(out) / "summary.json").read_text()) if (Path(out) / "summary.json").exists() else {}
    fig, axes = plt.subplots(2, 2, figsize=(11, 7))
    ax = axes[0][0]
    for z, k in wall:
        ax.plot(t, [1e6 * r[k] for r in rows], label=f"z = {z:g} mm")
    ax.set_xlabel("t [ms]")
    ax.set_ylabel("radial wall displacement [µm]")
    ax.legend(fontsize=7)
    ax = axes[0][1]
    if len(wall) >= 2:
        grid = [[1e6 * r[k] for r in rows] for _, k in wall]
        image = ax.imshow(grid, aspect="auto", origin="lower", cmap="viridis",
                          extent=[t[0], t[-1], wall[0][0], wall[-1][0]])
        fig.colorbar(image, ax=ax, label="radial displacement [µm]")
    ax.set_xlabel("t [ms]")
    ax.set_ylabel("z [mm]")
    ax.set_title("space-time map of the wall")
    ax = axes[1][0]
    for fraction in (0.2, 0.4, 0.6, 0.8):
        r = rows[min(len(rows) - 1, int(fraction * len(rows)))]
        ax.plot([z for z, _ in axis], [r[k] for _, k in axis], "o-", label=f"t = {1e3 * r[0]:.1f} ms")
    ax.set_xlabel("z [mm]")
    ax.set_ylabel("axis pressure [Pa]")
    ax.legend(fontsize=7)
    ax = axes[1][1]
    arrivals = [(z, summary[f"arrival_{i}_ms"]) for i, (z, _) in enumerate(wall) if f"arrival_{i}_ms" in summary]
    if arrivals:
        ax.plot([a for _, a in arrivals], [z for z, _ in arrivals], "o", label="half-peak arrival")
        t0 = arrivals[0][1]
        for key, style, name in (("wave_speed_m_s", "-", "measured"), ("moens_korteweg_m_s", "--", "Moens-Korteweg")):
            if key in summary:
                c = summary[key]  # m/s = mm/ms
                ax.plot([t0, arrivals[-1][1]], [arrivals[0][0], arrivals[0][0] + c * (arrivals[-1][1] - t0)], style,
                        label=f"{name}: {c:.2f} m/s")
        ax.legend(fontsize=8)
    ax.set_xlabel("t [ms]")
    ax.set_ylabel("z [mm]")
    ax.set_title("wave front")
    fig.tight_layout()
    fig.savefig(Path(out) / "fsi_wave.png", dpi=110)


def fsi_heart(out):
    """The left heart's PV loops (LV, LA: control-volume pressure against the chamber's 3D
    volume) and its traces of pressures, volumes, section flows and valve openings, with the
    valve events marked."""
    data = fsi_series(out)
    if data is None or "V_LV" not in data[0]:
        return
    header, rows = data
    column = {name: k for k, name in enumerate(header)}
    series = {name: [r[k] for r in rows] for name, k in column.items()}
    mmHg, mL = 1 / 133.322, 1e6
    events = valve_events(out)
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2))
    for ax, chamber in zip(axes, ("LV", "LA")):
        if f"p_{chamber}" in series:
            ax.plot([mL * v for v in series[f"V_{chamber}"]], [mmHg * p for p in series[f"p_{chamber}"]])
        ax.set_xlabel(f"V_{chamber} (3D) [mL]")
        ax.set_ylabel(f"p_{chamber} (control volume) [mmHg]")
        ax.set_title(f"{chamber} pressure-volume loop")
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(Path(out) / "heart_pv_loops.png", dpi=110)
    plt.close(fig)
    t = series["t"]
    panels = [("pressure [mmHg]", [n for n in ("p_LA", "p_LV", "p_AA", "p_in", "p_out") if n in series], mmHg),
              ("3D volume [mL]", ["V_LA", "V_LV", "V_AA"], mL),
              ("section flow [mL/s]", ["Q_in", "Q_out"], mL),
              ("valve opening", [n for n in series if n.startswith("c_")], 1)]
    fig, axes = plt.subplots(len(panels), 1, figsize=(8, 9), sharex=True)
    for ax, (label, names, scale) in zip(axes, panels):
        for name in names:
            ax.plot(t, [scale * v for v in series[name]], label=name)
        mark_valve_events(ax, events)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncol=5)
    axes[-1].set_xlabel("t [s]")
    axes[0].set_title("left heart: control volumes, chambers, sections, valves (-- opens, : closes)")
    fig.tight_layout()
    fig.savefig(Path(out) / "heart_traces.png", dpi=110)
    plt.close(fig)


def total_blood_volume(out):
    """The blood of the 3D fluid domain and of the 0D circulation together, at circulation.csv's
    times: blood_volume.csv, and its largest variation relative to the first total in
    summary.json. The fluid mesh of a step holds the wall of the step before, so the 3D volume
    lags its inflow by one step (a step's flow, about 1e-5 of the total)."""
    out = Path(out)
    fsi, circulation, summary = out / "fsi.csv", out / "circulation.csv", out / "summary.json"
    if not (fsi.exists() and circulation.exists() and summary.exists()):
        return
    figures = json.loads(summary.read_text())
    if "fluid_volume_initial_m3" not in figures:
        return
    data = fsi_series(out)
    if data is None:
        return
    header, rows = data
    column = {name: k for k, name in enumerate(header)}
    V_3D = {round(r[0], 9): 1e6 * (figures["fluid_volume_initial_m3"] + r[column["fluid_volume_change"]]) for r in rows}
    V_3D[0.0] = 1e6 * figures["fluid_volume_initial_m3"]
    lines, totals = ["t [s],V_3D [mL],V_0D [mL],V_total [mL]"], []
    for r in csv.DictReader(circulation.open()):
        t = round(float(r["t [s]"]), 9)
        if t in V_3D:
            V_0D = float(r["V_total [mL]"])
            totals.append(V_3D[t] + V_0D)
            lines.append(f"{t:.10g},{V_3D[t]:.10g},{V_0D:.10g},{totals[-1]:.10g}")
    if not totals:
        return
    (out / "blood_volume.csv").write_text("\n".join(lines) + "\n")
    figures["blood_volume_3D_0D_variation_relative"] = (max(totals) - min(totals)) / totals[0]
    summary.write_text(json.dumps(figures, indent=2) + "\n")


def main(out):
    fluid_traces(out)
    fsi_wave(out)
    fsi_heart(out)
    total_blood_volume(out)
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
