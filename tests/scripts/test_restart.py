"""Checkpoint and restart of a real coupled run (docs/reliability.md): electromechanics_lv
(ep_solver, mechanics_fsi_solver and circulation_solver, with the cavity's IQN-ILS history) for
six steps with a checkpoint every three. A run killed after the checkpoint and continued with
--restart, on the same rank counts or on others, and a finished run extended by more steps, must
write the tables of a run that was never interrupted."""

import csv
import re
import shutil
import subprocess
import unittest

from support import LAUNCHER, SOURCE, TemporaryFolder, environment, scene

PYTHON = "/usr/bin/python3"
TABLES = ("probes.csv", "force.csv", "dynamics.csv", "circulation.csv", "shortening.csv")
# The tables print 10 significant digits. On the same rank counts a restart repeats the
# arithmetic; MUMPS and hypre on OpenBLAS still differ from run to run in the last bits on some
# processors (tests/scripts/support.py), which can flip a printed last digit. On other rank
# counts the sums run in another order: round-off, amplified by the steps that follow.
SAME_RANKS = 1e-9
OTHER_RANKS = 1e-8


def short_scene(tmp, name, end="0.006", ranks="ep:2, mechanics:2, circulation:1"):
    text = (SOURCE / "configs" / "electromechanics_lv.prm").read_text()
    text = re.sub(r"set Name\s*=.*", f"set Name = {name}", text)
    text = re.sub(r"set Participants\s*=.*", f"set Participants = {ranks}", text)
    text = re.sub(r"set Number of beats\s*=.*", f"set Number of beats = 1\n  set End time = {end}", text)
    text = re.sub(r"set Prepacing beats\s*=.*", "set Prepacing beats = 2", text)
    text = re.sub(r"set Output every\s*=.*", "set Output every = 1\n  set Checkpoint every = 3", text)
    return scene(tmp, text, f"{name}_{end}_{ranks.count(':2')}.prm")


def launch(tmp, path, *extra, fault=None):
    env = dict(environment(tmp), **({"HEART_FAULT": fault} if fault else {}))
    return subprocess.run([PYTHON, LAUNCHER, "run", path, *extra], cwd=SOURCE, capture_output=True, text=True,
                          timeout=600, env=env)


class ElectromechanicsRestart(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.folder = TemporaryFolder()
        cls.tmp = cls.folder.__enter__()
        r = launch(cls.tmp, short_scene(cls.tmp, "whole"))
        assert r.returncode == 0, r.stdout + r.stderr

    @classmethod
    def tearDownClass(cls):
        cls.folder.__exit__(None, None, None)

    def assert_same_tables(self, name, tolerance):
        """Every table of run `name` has the uninterrupted run's rows, each column within
        `tolerance` of its largest magnitude."""
        for table in TABLES:
            whole = list(csv.reader((self.tmp / "whole" / table).read_text().splitlines()))
            other = list(csv.reader((self.tmp / name / table).read_text().splitlines()))
            self.assertEqual(whole[0], other[0], table)
            self.assertEqual(len(whole), len(other), f"{table}: rows (none duplicated, none lost)")
            for column in range(len(whole[0])):
                a = [float(row[column]) for row in whole[1:]]
                b = [float(row[column]) for row in other[1:]]
                scale = max([abs(x) for x in a] + [1e-300])
                worst = max([abs(x - y) for x, y in zip(a, b)] + [0.0])
                self.assertLessEqual(worst, tolerance * scale, f"{table}, column {whole[0][column]}")

    def kill_after_checkpoint(self, name):
        """The run killed (SIGKILL, mechanics_fsi_solver) in step 5, after the checkpoint of step 3."""
        r = launch(self.tmp, short_scene(self.tmp, name), fault="mechanics_fsi_solver:5:kill")
        self.assertNotEqual(r.returncode, 0, r.stdout)
        # Every program has step 3; one that ran ahead (ep_solver's step 6 needs only d^5) may
        # have a later one, which the restart does not take: it is not every program's.
        files = {p.name for p in (self.tmp / name / "checkpoint").iterdir()}
        for program in ("circulation", "ep", "mechanics"):
            self.assertIn(f"{program}.step000000003.h5", files)
        self.assertFalse([f for f in files if f.endswith(".partial")], files)

    def test_a_killed_run_continues_to_the_same_tables(self):
        self.kill_after_checkpoint("cut")
        r = launch(self.tmp, short_scene(self.tmp, "cut"), "--restart")
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        log = (self.tmp / "cut" / "logs" / "mpirun.log").read_text()
        for program in ("ep_solver", "mechanics_fsi_solver", "circulation_solver"):
            self.assertRegex(log, rf"\[{program} 0\] continuing from .*step000000003\.h5")
        self.assert_same_tables("cut", SAME_RANKS)
        # The series lists every step once, the files after the checkpoint rewritten.
        for series in ("fields.pvd", "displacement.pvd"):
            self.assertEqual((self.tmp / "cut" / series).read_text().count("<DataSet"), 7, series)

    def test_another_rank_count_continues_within_round_off(self):
        self.kill_after_checkpoint("ranks")
        r = launch(self.tmp, short_scene(self.tmp, "ranks", ranks="ep:1, mechanics:1, circulation:1"), "--restart")
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assert_same_tables("ranks", OTHER_RANKS)

    def test_a_finished_run_goes_on_for_more_steps(self):
        r = launch(self.tmp, short_scene(self.tmp, "more", end="0.004"))
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        r = launch(self.tmp, short_scene(self.tmp, "more"), "--restart")
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assert_same_tables("more", SAME_RANKS)

    def test_a_recorded_run_is_not_continued(self):
        path = short_scene(self.tmp, "recorded")
        path.write_text(path.read_text().replace("subsection Coupling\n", "subsection Coupling\n  set Record = true\n"))
        shutil.copytree(self.tmp / "whole" / "checkpoint", self.tmp / "recorded" / "checkpoint")
        r = launch(self.tmp, path, "--restart")
        self.assertEqual(r.returncode, 2, r.stdout + r.stderr)
        self.assertIn("Coupling/Record", r.stderr)


if __name__ == "__main__":
    unittest.main()
