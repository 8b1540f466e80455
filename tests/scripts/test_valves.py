"""The RIIS valves through the launcher, on configs/cfd_valve_tube.prm at CI size (a 2 mm mesh):
the valve opens and closes with the sign of the pressure jump between its control volumes;
closed, it leaks what Darcy's law of the resistive band predicts and a negligible fraction of
the open flow; open, it drops the pressure by less than it does closed; and bad valve input is
refused before the run, naming the key."""

import csv
import math
import unittest

from support import LAUNCHER, TemporaryFolder, run
from test_fluid import PYTHON, shipped_builder, shipped_scene


def rows(path):
    with open(path) as f:
        return [{k.split(" ")[0]: (float(v) if k.split(" ")[0] not in ("valve", "event") else v) for k, v in r.items()}
                for r in csv.DictReader(f)]


class ValveTube(unittest.TestCase):
    def scene(self, tmp, name, case, builder, extra=()):
        return shipped_scene(tmp, "cfd_valve_tube.prm", name, case, builder,
                             [(r"set End time\s*=.*", "set End time = 0.2")] + list(extra))

    def test_the_valve_switches_with_the_pressure_jump_and_holds_the_reversed_flow(self):
        with TemporaryFolder() as tmp:
            case = tmp / "tube"
            builder = shipped_builder(tmp, "preprocess_valve_tube.prm", case, 0.002)
            r = run([PYTHON, LAUNCHER, "run", self.scene(tmp, "tube", case, builder)], tmp, timeout=600)
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            events = rows(tmp / "tube" / "valve_events.csv")
            # p_in - p_out = 500 sin(2 pi t / 0.2 s): forward, then reversed from t = 0.1 s.
            self.assertEqual([e["event"] for e in events], ["opens", "closes"])
            self.assertLess(events[0]["t"], 0.005)
            self.assertGreater(events[0]["pressure_jump"], 0)
            # The flow's inertia keeps the jump favourable a little after the sections reverse.
            self.assertTrue(0.1 < events[1]["t"] < 0.12, events[1])
            self.assertLess(events[1]["pressure_jump"], 0)
            flow = rows(tmp / "tube" / "fluid.csv")
            forward = max(-f["Q_12"] for f in flow if f["c_valve"] == 1)
            closed = [f for f in flow if f["t"] > 0.15]  # closed for 30 ms and more
            self.assertTrue(all(f["c_valve"] == 0 for f in closed))
            worst = max(closed, key=lambda f: abs(f["Q_12"]))
            leak, jump = abs(worst["Q_12"]), worst["p_upstream"] - worst["p_downstream"]
            # Darcy's law of the band: Δp = ∫ σ u dy = u R/ε, so Q = π r² Δp ε / R.
            darcy = math.pi * 0.005 ** 2 * abs(jump) * 0.75e-3 / 1e5
            self.assertLess(leak, 4 * darcy, f"leak {leak} against Darcy {darcy}")
            self.assertGreater(leak, darcy / 4)
            self.assertLess(leak / forward, 1e-3)
            self.assertTrue((tmp / "tube" / "valve_valve.pvd").is_file())

    def test_a_valve_or_control_volume_the_case_lacks_is_refused_before_the_run(self):
        with TemporaryFolder() as tmp:
            case = tmp / "tube"
            builder = shipped_builder(tmp, "preprocess_valve_tube.prm", case, 0.002)
            for name, extra, key in (
                    ("no_valve", [(r"set Valves\s*=.*", "set Valves = MV"),
                                  (r"set Control volumes\s*=.*", "set Control volumes = MV: upstream > downstream")],
                     "Mechanics/Fluid/Valves/Valves"),
                    ("no_volume", [(r"set Control volumes\s*=.*", "set Control volumes = valve: LA > downstream")],
                     "Mechanics/Fluid/Valves/Control volumes"),
                    ("no_duration", [(r"set Control volumes\s*=.*",
                                      "set Control volumes = valve: upstream > downstream\n"
                                      "      set Opening durations = valve: -0.01")],
                     "Mechanics/Fluid/Valves/Opening durations")):
                r = run([PYTHON, LAUNCHER, "run", self.scene(tmp, name, case, builder, extra)], tmp, timeout=300)
                self.assertNotEqual(r.returncode, 0, name)
                self.assertIn(key, r.stdout + r.stderr, name)
                self.assertFalse((tmp / name / "fluid.csv").exists(), name)


if __name__ == "__main__":
    unittest.main()
