"""ale_solver through the launcher on the pipe of configs/ale_pipe_stress.prm at CI size: the
lifted volume against the analytical volume of the contracted pipe for both liftings, an
inversion that stops the run with the step and the place while the outputs stay readable, and
a bad formulation refused before the run."""

import csv
import json
import math
import unittest

from support import LAUNCHER, TemporaryFolder, run
from test_fluid import PYTHON, shipped_builder, shipped_scene


def read_rows(path):
    with open(path) as f:
        return [{k.split(" ")[0]: float(v) for k, v in row.items()} for row in csv.DictReader(f)]


class Ale(unittest.TestCase):
    def stress_scene(self, tmp, name, case, builder, lifting, end_time):
        return shipped_scene(tmp, "ale_pipe_stress.prm", name, case, builder,
                             [(r"set Lifting\s*=.*", lifting), (r"set End time\s*=.*", f"set End time = {end_time}")])

    def test_both_liftings_enclose_the_analytical_volume_of_the_contracted_pipe(self):
        # The wall r = R (1 - t sin(pi z / L)) encloses V / V0 = 1 - (4/pi) t + t^2 / 2: the
        # lifted mesh must fill it (to the faceting of the coarse wall), whatever the lifting.
        t = 0.5
        exact = -(4 / math.pi) * t + t * t / 2
        with TemporaryFolder() as tmp:
            case = tmp / "pipe"
            builder = shipped_builder(tmp, "preprocess_womersley_pipe.prm", case, 0.0015)
            for name, lifting in (("nonlinear", "set Lifting = nonlinear"),
                                  ("harmonic", "set Lifting = harmonic\n  set Stiffening exponent = 1")):
                r = run([PYTHON, LAUNCHER, "run", self.stress_scene(tmp, name, case, builder, lifting, t)], tmp,
                        timeout=300)
                self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
                rows = read_rows(tmp / name / "ale.csv")
                self.assertAlmostEqual(rows[-1]["t"], t)
                self.assertLess(abs(rows[-1]["volume_change"] - exact), 2e-3, name)
                self.assertEqual(max(r["inverted_elements"] for r in rows), 0)
                self.assertGreater(min(r["min_det_F"] for r in rows), 0.1)
                s = json.loads((tmp / name / "summary.json").read_text())
                # Newton from the last step's solution: a few iterations; the harmonic lifting is one solve.
                self.assertLessEqual(s["ale_newton_iterations_per_step"], 5 if name == "nonlinear" else 1)
                self.assertTrue((tmp / name / "d_ale.pvd").is_file())

    def test_an_inverted_element_stops_the_run_naming_the_step_and_keeps_the_outputs(self):
        with TemporaryFolder() as tmp:
            case = tmp / "pipe"
            builder = shipped_builder(tmp, "preprocess_womersley_pipe.prm", case, 0.0015)
            path = self.stress_scene(tmp, "inverts", case, builder, "set Lifting = harmonic", 1)
            r = run([PYTHON, LAUNCHER, "run", path], tmp, timeout=300)
            self.assertNotEqual(r.returncode, 0)
            self.assertRegex(r.stdout + r.stderr, r"inverted element\(s\) in time step \d+ \(t = [0-9.]+ s\), one at \(")
            rows = read_rows(tmp / "inverts" / "ale.csv")
            self.assertGreater(len(rows), 10)
            self.assertLess(rows[-1]["t"], 1)
            self.assertGreater(rows[-1]["min_det_F"], 0, "only valid states are recorded")
            s = json.loads((tmp / "inverts" / "summary.json").read_text())
            self.assertGreater(s["ale_failed_at_s"], rows[-1]["t"])

    def test_an_incremental_nonlinear_lifting_is_refused_before_the_run(self):
        with TemporaryFolder() as tmp:
            case = tmp / "pipe"
            builder = shipped_builder(tmp, "preprocess_womersley_pipe.prm", case, 0.0015)
            path = self.stress_scene(tmp, "refused", case, builder,
                                     "set Lifting = nonlinear\n  set Formulation = incremental", 0.1)
            r = run([PYTHON, LAUNCHER, "run", path], tmp, timeout=120)
            self.assertNotEqual(r.returncode, 0)
            self.assertIn("ALE/Formulation", r.stdout + r.stderr)
            self.assertFalse((tmp / "refused" / "ale.csv").exists())


if __name__ == "__main__":
    unittest.main()
