#!/usr/bin/env python3
"""The valve tube (docs/valves.md): configs/cfd_valve_tube.prm for a few valve resistances R,
without the valve, and with the valve held open. For each: the switching times, the flow at the
forward peak of the pressure difference (t = 0.061 s) and at its reversed peak with the valve
closed (t = 0.161 s), the leakage fraction between them, the closed valve's leak against Darcy's
law of the resistive band (Q = pi r^2 dp eps / R), the pressure drop between the control volumes
at the forward peak, and the cost. Writes output/bench/valve_tube.csv.

`refinement`: the paper's valve and the valveless tube on meshes of h = 1.5, 1, 0.75 and 0.5 mm
(the band is 2 eps = 1.5 mm thick): the closed valve's leak against Darcy's law, and the open
valve's flow against the valveless tube's, as h falls below eps. Writes
output/bench/valve_tube_refinement.csv."""

import csv
import json
import math
import re
import sys
import tempfile
from pathlib import Path

from bench_support import ROOT, launch, scene_with, timer

VARIANTS = {"R 1e4": "set Resistance = 1e4", "R 1e5 (paper)": "", "R 1e6": "set Resistance = 1e6",
            "held open": "set State = open", "no valve": "set Valves ="}


MESH_SIZES_MM = [1.5, 1.0, 0.75, 0.5]


def case(root, h_mm):
    """A preprocessing scene of the valve tube at mesh size h, writing its case under root."""
    path = root / f"preprocess_valve_tube_{h_mm:g}mm.prm"
    path.write_text(scene_with(ROOT / "configs" / "preprocess_valve_tube.prm",
                               {"Name": path.stem, "Case folder": root / f"valve_tube_{h_mm:g}mm",
                                "Mesh size": f"{h_mm * 1e-3:g}", "Participants": "preprocess:2"}))
    return path


def scene(root, name, extra, builder=None):
    values = {"Name": name, "Output every": 1000}
    if builder:
        values.update({"Folder": root / builder.stem.replace("preprocess_", ""), "Preprocessing scene": builder})
    text = scene_with(ROOT / "configs" / "cfd_valve_tube.prm", values)
    text = re.sub(r"(set Control volumes\s*=.*)", r"\1\n      " + extra, text)
    path = root / f"{name}.prm"
    path.write_text(text)
    return path


def at(rows, t):
    return min(rows, key=lambda r: abs(r["t"] - t))


def measure(root, label, extra, builder=None):
    """One run of the valve tube: its row of the table."""
    name = re.sub(r"\W+", "_", label + (f" {builder.stem}" if builder else "")).strip("_")
    launch(scene(root, name, extra, builder), root)
    with open(root / name / "fluid.csv") as f:
        rows = [{k.split(" ")[0]: float(v) for k, v in r.items()} for r in csv.DictReader(f)]
    events = []
    if (root / name / "valve_events.csv").exists():
        with open(root / name / "valve_events.csv") as f:
            events = [f"{e['event']} {float(e['t [s]']):.3f}" for e in csv.DictReader(f)]
    forward, backward = at(rows, 0.061), at(rows, 0.161)
    resistance = {"R 1e4": 1e4, "R 1e6": 1e6}.get(label, 1e5)
    jump = backward.get("p_upstream", float("nan")) - backward.get("p_downstream", float("nan"))
    log = root / name / "logs" / "mechanics_fsi_solver.log"
    steps = len(rows)
    return {"variant": label, "events": "; ".join(events),
            "Q_forward_m3_per_s": -forward["Q_12"], "Q_reversed_m3_per_s": -backward["Q_12"],
            "leakage_fraction": abs(backward["Q_12"] / forward["Q_12"]),
            "darcy_leak_m3_per_s": math.pi * 0.005 ** 2 * abs(jump) * 0.75e-3 / resistance,
            "pressure_drop_forward_Pa": forward.get("p_upstream", float("nan")) - forward.get("p_downstream", float("nan")),
            "ms_per_step": 1e3 * timer(log, "total") / steps,
            "valve_band_ms_per_step": 1e3 * timer(log, "valve signed distance and band") / steps,
            "vertices": json.loads((root / name / "summary.json").read_text())["fluid_vertices"]}


def show(row):
    print(" ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in row.items()), flush=True)


def variants(root):
    for label, extra in VARIANTS.items():
        yield measure(root, label, extra)


def refinement(root):
    """The paper's valve and the valveless tube per mesh size, with the two ratios that have a
    limit: Darcy's leak over the measured one, and the open valve's flow over the valveless."""
    for h_mm in MESH_SIZES_MM:
        builder = case(root, h_mm)
        valve, valveless = measure(root, "R 1e5 (paper)", "", builder), measure(root, "no valve", "set Valves =", builder)
        valve["leak_over_darcy"] = abs(valve["Q_reversed_m3_per_s"]) / valve["darcy_leak_m3_per_s"]
        valve["open_over_valveless"] = valve["Q_forward_m3_per_s"] / valveless["Q_forward_m3_per_s"]
        for row in (valve, valveless):
            yield {"h_mm": h_mm, **row}


def main(mode):
    out = ROOT / "output" / "bench"
    out.mkdir(parents=True, exist_ok=True)
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        for row in (refinement if mode == "refinement" else variants)(Path(tmp)):
            show(row)
            results.append(row)
    path = out / ("valve_tube_refinement.csv" if mode == "refinement" else "valve_tube.csv")
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(results[0]))
        writer.writeheader()
        writer.writerows(results)
    print(f"written {path}")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "quick")
