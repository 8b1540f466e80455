"""The fluid block of mechanics_fsi_solver through the launcher, on the shipped scenes at CI
size: the geometric conservation law on a moving mesh, and the DFG 3D-1Z channel (both time
schemes reach the same steady state; drag, lift and mass balance)."""

import json
import re
import unittest

from support import LAUNCHER, SOURCE, TemporaryFolder, run, scene

PYTHON = "/usr/bin/python3"


def shipped_scene(tmp, config, name, case, builder, replacements=()):
    """A shipped scene with its name, case folder and preprocessing scene redirected into tmp."""
    text = (SOURCE / "configs" / config).read_text()
    text = re.sub(r"set Name\s*=.*", f"set Name = {name}", text)
    text = re.sub(r"set Folder\s*=.*", f"set Folder = {case}", text)
    text = re.sub(r"set Preprocessing scene\s*=.*", f"set Preprocessing scene = {builder}", text)
    for pattern, value in replacements:
        text = re.sub(pattern, value, text)
    return scene(tmp, text, f"{name}.prm")


def shipped_builder(tmp, config, case, mesh_size):
    text = (SOURCE / "configs" / config).read_text()
    text = re.sub(r"set Case folder\s*=.*", f"set Case folder = {case}", text)
    text = re.sub(r"set Mesh size\s*=.*", f"set Mesh size = {mesh_size}", text)
    return scene(tmp, text, "builder.prm")


class Fluid(unittest.TestCase):
    def run_scene(self, tmp, path, name):
        r = run([PYTHON, LAUNCHER, "run", path], tmp, timeout=900)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertTrue((tmp / name / "flow.pvd").is_file())
        self.assertTrue((tmp / name / "fluid.csv").is_file())
        return json.loads((tmp / name / "summary.json").read_text())

    def test_uniform_flow_stays_uniform_on_a_moving_mesh(self):
        with TemporaryFolder() as tmp:
            case = tmp / "pipe"
            builder = shipped_builder(tmp, "preprocess_womersley_pipe.prm", case, 0.0015)
            s = self.run_scene(tmp, shipped_scene(tmp, "cfd_moving_pipe.prm", "gcl", case, builder), "gcl")
            self.assertTrue((tmp / "gcl" / "fields" / "flow_mesh_0000.pvtu").is_file())
            # U = 0.1 m/s; the solver tolerance is 1e-10.
            self.assertLess(s["velocity_error_max_over_run_m_per_s"], 1e-9)
            self.assertLess(abs(s["Q_12_m3_per_s"] + s["Q_13_m3_per_s"]), 1e-14)
            self.assertLess(abs(s["p_13_Pa"]), 1e-9)

    def test_mesh_tags_the_scene_does_not_match_are_named_before_the_run(self):
        with TemporaryFolder() as tmp:
            case = tmp / "pipe"
            builder = shipped_builder(tmp, "preprocess_womersley_pipe.prm", case, 0.003)
            for replacement, message in (("set Wall boundaries     = 20, 77",
                                          "Mechanics/Fluid/Wall boundaries = '20, 77': "
                                          "no face of the case's fluid mesh has the tag 77"),
                                         ("set Wall boundaries     =", "the boundary id 20 has no condition")):
                path = shipped_scene(tmp, "cfd_womersley.prm", "tags", case, builder,
                                     [(r"set Wall boundaries\s*=.*", replacement)])
                r = run([PYTHON, LAUNCHER, "run", path], tmp, timeout=300)
                self.assertNotEqual(r.returncode, 0)
                self.assertIn(message, r.stdout + r.stderr)
                self.assertFalse((tmp / "tags" / "fluid.csv").exists(), "refused before the time loop")

    def test_non_finite_boundary_data_stops_the_run_naming_key_and_place(self):
        with TemporaryFolder() as tmp:
            case = tmp / "pipe"
            builder = shipped_builder(tmp, "preprocess_womersley_pipe.prm", case, 0.003)
            path = shipped_scene(tmp, "cfd_womersley.prm", "nan", case, builder,
                                 [(r"set Pressure boundaries\s*=.*", "set Pressure boundaries = 12: 50*sqrt(t - 0.005); 13: 0")])
            r = run([PYTHON, LAUNCHER, "run", path], tmp, timeout=300)
            self.assertNotEqual(r.returncode, 0)
            self.assertIn("Mechanics/Fluid/Pressure boundaries: p_N of id 12 is not finite at t = 0.002", r.stdout + r.stderr)
            # The steps before stay readable.
            self.assertTrue((tmp / "nan" / "fluid.csv").is_file())

    def test_dfg_channel_schemes_agree_and_balance_mass(self):
        with TemporaryFolder() as tmp:
            case = tmp / "dfg"
            builder = shipped_builder(tmp, "preprocess_dfg_channel.prm", case, 0.06)
            results = {}
            for scheme in ("newton", "semi-implicit"):
                name = "dfg_" + scheme.replace("-", "_")
                path = shipped_scene(tmp, "cfd_dfg_3d1z.prm", name, case, builder,
                                     [(r"set Newton tolerance\s*=.*", f"set Newton tolerance = 1e-8\n"
                                                                      f"    set Time scheme = {scheme}")])
                results[scheme] = self.run_scene(tmp, path, name)
            newton, semi = results["newton"], results["semi-implicit"]
            # At steady state the semi-implicit step is the Newton residual's fixed point.
            self.assertAlmostEqual(semi["c_D"] / newton["c_D"], 1.0, delta=2e-3)
            # A coarse mesh (h = 6 cm, 1.5 cm at the cylinder; 7 k vertices): c_D within 15 % of
            # 6.18533 (the ladder of docs/fluid.md converges to it).
            self.assertAlmostEqual(newton["c_D"], 6.18533, delta=0.15 * 6.18533)
            self.assertGreater(newton["delta_p_Pa"], 0)
            self.assertLess(abs(newton["Q_12_m3_per_s"] + newton["Q_13_m3_per_s"]), 1e-6 * abs(newton["Q_12_m3_per_s"]))
            self.assertLess(newton["newton_iterations_per_step"], 6)


if __name__ == "__main__":
    unittest.main()
