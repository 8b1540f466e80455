"""ale_solver through the launcher on the pipe of configs/ale_pipe_stress.prm at CI size: the
lifted volume against the analytical volume of the contracted pipe for both liftings, an
inversion that stops the run with the step and the place while the outputs stay readable, a
bad formulation refused before the run; the left-heart stress test of configs/ale_stress.prm
(three liftings compared, their volumes against the volume enclosed by the prescribed wall);
and coupled to a stand-in for mechanics_fsi_solver
(tests/protocol/fake_wall.cc) that sends d^n on Σ and receives d_ALE, against the same lifting
run alone, then replayed from the recording."""

import csv
import json
import math
import subprocess
import unittest

from support import BUILD, LAUNCHER, TemporaryFolder, environment, run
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


def read_msh(path):
    """Vertices and the boundary triangles (tag, vertices) of a gmsh 2.2 mesh, each triangle
    oriented outwards (away from the fourth vertex of its tetrahedron)."""
    lines = path.read_text().split("\n")
    i = lines.index("$Nodes")
    X = {int(l.split()[0]): tuple(map(float, l.split()[1:4])) for l in lines[i + 2:i + 2 + int(lines[i + 1])]}
    j = lines.index("$Elements")
    triangles, opposite = [], {}
    for line in lines[j + 2:j + 2 + int(lines[j + 1])]:
        a = list(map(int, line.split()))
        v = a[3 + a[2]:]
        if a[1] == 2:
            triangles.append((a[3], v))
        elif a[1] == 4:
            for k in range(4):
                opposite[frozenset(v[:k] + v[k + 1:])] = v[k]
    oriented = []
    for tag, (a, b, c) in triangles:
        u, w, r = ([X[k][q] - X[a][q] for q in range(3)] for k in (b, c, opposite[frozenset((a, b, c))]))
        n = (u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0])
        oriented.append((tag, (a, c, b) if sum(n[q] * r[q] for q in range(3)) > 0 else (a, b, c)))
    return X, oriented


def enclosed_volume(triangles, points, origin):
    """The volume a closed, outward-oriented triangulated surface encloses (divergence theorem)."""
    volume = 0
    for _, vertices in triangles:
        a, b, c = ([points[k][q] - origin[q] for q in range(3)] for k in vertices)
        volume += (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
                   + a[2] * (b[0] * c[1] - b[1] * c[0])) / 6
    return volume


def systolic_wall(x, y, z, t):
    """ALE/Boundary displacement of configs/ale_stress.prm."""
    radial = min(1, max(0, (0.014 - z) / 0.02))
    return (-0.5 * t * x * radial, -0.5 * t * y * radial,
            -0.012 * t * min(1, (z + 0.062) / 0.076, max(0, (0.0476 - z) / 0.0296)))


class LeftHeartStress(unittest.TestCase):
    def test_three_liftings_fill_the_volume_the_wall_encloses_and_report_their_table(self):
        with TemporaryFolder() as tmp:
            case = tmp / "left_heart"
            builder = shipped_builder(tmp, "preprocess_left_heart.prm", case, 0.005)
            path = shipped_scene(tmp, "ale_stress.prm", "stress", case, builder,
                                 [(r"set Time step\s*=.*", "set Time step = 0.05"),
                                  (r"set End time\s*=.*", "set End time = 0.8"),
                                  (r"set Compare liftings\s*=.*", "set Compare liftings = nonlinear, harmonic chi=1, "
                                                                  "linear elastic\n  set Cavity subdomain = 11"),
                                  (r"set Compare at ejection fraction\s*=.*", "set Compare at ejection fraction = 0.5")])
            r = run([PYTHON, LAUNCHER, "run", path], tmp, timeout=600)
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            with open(tmp / "stress" / "liftings.csv") as f:
                table = list(csv.DictReader(f))
            self.assertEqual([row["lifting"] for row in table], ["nonlinear", "harmonic chi=1", "linear elastic"])
            X, triangles = read_msh(case / "fluid.msh")
            moving = {k for tag, vertices in triangles if tag == 20 for k in vertices}
            # The LV cavity as the wall bounds it: its Σ, closed by the base plane, which descends rigidly.
            lv = [f for f in triangles if f[0] == 20 and all(X[k][2] <= 0.014 + 1e-9 for k in f[1])]
            V0, C0 = enclosed_volume(triangles, X, (0, 0, 0)), enclosed_volume(lv, X, (0, 0, 0.014))
            for row in table:
                self.assertEqual(row["survived"], "1", row)
                self.assertGreater(float(row["worst_quality_at"]), 1)
                rows = read_rows(tmp / "stress" / row["lifting"].replace(" ", "_").replace("=", "") / "ale.csv")
                self.assertEqual(len(rows), 16)
                self.assertAlmostEqual(float(row["largest_ejection_fraction"]), rows[-1]["ejection_fraction"], places=6)
                for step in rows:
                    t = step["t"]
                    P = {k: tuple(x[q] + (systolic_wall(*x, t)[q] if k in moving else 0) for q in range(3))
                         for k, x in X.items()}
                    # A P1 mesh's volume is fixed by its boundary, whatever the lifting does inside.
                    self.assertAlmostEqual(step["volume_change"], enclosed_volume(triangles, P, (0, 0, 0)) / V0 - 1,
                                           delta=1e-8)
                    # The cavity's lid (the LV-ring interface) is lifted, not prescribed: it bulges, by
                    # up to 2.7 % of the ejection fraction (the linear elastic lifting, docs/ale.md).
                    wall_ejection = 1 - enclosed_volume(lv, P, (0, 0, 0.014 - 0.012 * t)) / C0
                    self.assertAlmostEqual(step["ejection_fraction"], wall_ejection, delta=0.03 * wall_ejection)
                self.assertTrue(all(b["ejection_fraction"] > a["ejection_fraction"] for a, b in zip(rows, rows[1:])))
            # From the extrapolated guess, about two Newton iterations per step.
            self.assertLessEqual(float(table[0]["newton_per_step"]), 3)


CONTRACTION = "-{t}*x*sin(62.83185307*z); -{t}*y*sin(62.83185307*z); 0"


def coupled_scene(case, builder, name, source, wall):
    return (f"subsection Scene\n  set Name = {name}\n  set Participants = ale:2{', mechanics:1' if source == 'mechanics' else ''}\nend\n"
            f"subsection Case\n  set Folder = {case}\n  set Preprocessing scene = {builder}\nend\n"
            "subsection Time\n  set Time step = 0.025\n  set End time = 0.25\nend\n"
            "subsection Coupling\n  set Record = true\n  set Replay tolerance = 1e-8\nend\n"
            "subsection ALE\n  set Lifting = nonlinear\n  set Newton tolerance = 1e-8\n  set Linear tolerance = 1e-8\n"
            f"  set Wall displacement source = {source}\n  set Boundary displacement = {wall}\nend\n"
            + (f"subsection Mechanics\n  set Wall displacement = {CONTRACTION.format(t='t')}\nend\n"
               if source == "mechanics" else ""))


class Coupled(unittest.TestCase):
    def mpirun(self, tmp, apps, scene_path, replay=None):
        command = ["mpirun", "--oversubscribe", "--bind-to", "none"]
        for i, (program, ranks) in enumerate(apps):
            command += ([":"] if i else []) + ["-np", str(ranks), str(program), str(scene_path)]
            command += ["--replay", str(replay)] if replay else []
        env = environment(tmp)
        env["OMPI_MCA_mpi_yield_when_idle"] = "1"
        return subprocess.run(command, env=env, capture_output=True, text=True, timeout=300)

    def test_coupled_lifting_equals_the_lifting_alone_and_replays(self):
        with TemporaryFolder() as tmp:
            case = tmp / "pipe"
            builder = shipped_builder(tmp, "preprocess_womersley_pipe.prm", case, 0.0015)
            # The case folder first (the launcher builds it for the stand-alone run).
            alone = tmp / "alone.prm"
            # d_ALE^{n+1} lifts d^n: alone, the wall function is the fake's one step earlier.
            alone.write_text(coupled_scene(case, builder, "alone", "function", CONTRACTION.format(t="(t-0.025)")))
            r = run([PYTHON, LAUNCHER, "run", alone], tmp, timeout=300)
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            coupled = tmp / "coupled.prm"
            coupled.write_text(coupled_scene(case, builder, "coupled", "mechanics", "0; 0; 0"))
            r = self.mpirun(tmp, [(BUILD / "bin" / "ale_solver", 2), (BUILD / "tests" / "protocol" / "fake_wall", 1)],
                            coupled)
            self.assertEqual(r.returncode, 0, r.stdout[-3000:] + r.stderr[-3000:])
            got, expected = read_rows(tmp / "coupled" / "ale.csv"), read_rows(tmp / "alone" / "ale.csv")
            self.assertEqual(len(got), 10)
            for a, b in zip(got, expected):
                for key in ("min_det_F", "worst_quality", "volume_change"):
                    self.assertAlmostEqual(a[key], b[key], delta=1e-9 * abs(b[key]) + 1e-14, msg=key)
            # The fake checked d_ALE = d on Σ at every step; it received 10 fields.
            self.assertEqual(len(read_rows(tmp / "coupled" / "fake_wall.csv")), 10)
            # Alone from the recording, on the same and on another rank count: the same d_ALE to
            # 1e-8 of its largest value, the solvers' tolerance (not bitwise: docs/ale.md, replay).
            for ranks in (2, 1):
                r = self.mpirun(tmp, [(BUILD / "bin" / "ale_solver", ranks)], coupled,
                                replay=tmp / "coupled" / "recording")
                self.assertEqual(r.returncode, 0, r.stdout[-3000:] + r.stderr[-3000:])
                self.assertRegex(r.stdout + r.stderr, r"replay: channel 'd_ALE' over 10 records: largest difference")


if __name__ == "__main__":
    unittest.main()
