#!/usr/bin/env python3
"""Networked: one seeded lockstep episode in-process and multi-process (every service a
process over UDP multicast, launched from procman/sim.pmd, recorded by lcm-logger) gives the
same report; the recording replays (in-process through the project's log reader, and
through lcm-logplayer into fresh processes) to the same plan decisions, fused clouds and
mesh; a replay with another planner config is caught; bad input is refused before anything
runs.

Args: BIN_DIR. Run it through tests/integration/run_in_netns.sh.
"""
import json
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BIN = sys.argv.pop(1) if len(sys.argv) > 1 else os.path.join(ROOT, "build", "bin")
EPISODE = ["--object", "l_block", "--planner", "fixed", "--seed", "3", "--budget-s", "12"]
# Wall-clock figures: not part of the data path.
NOT_COMPARED = {"mode", "wall_s", "timings_ms", "log"}


def run(tool, *args):
    return subprocess.run([os.path.join(BIN, tool), *args], capture_output=True, text=True, timeout=300)


def data_path(report):
    out = {k: v for k, v in report.items() if k not in NOT_COMPARED}
    out["plan_steps"] = [{k: v for k, v in s.items() if k != "planning_ms"} for s in report["plan_steps"]]
    return out


class EpisodeModesTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="aurora_modes_")
        cls.ip = os.path.join(cls.tmp, "ip")
        cls.mp = os.path.join(cls.tmp, "mp")
        cls.ip_run = run("aurora-run", *EPISODE, "--in-process", "--out", cls.ip)
        cls.mp_run = run("aurora-run", *EPISODE, "--out", cls.mp)
        cls.log = os.path.join(cls.mp, "run", "session.lcmlog")

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def report(self, d):
        with open(os.path.join(d, "report.json")) as f:
            return json.load(f)

    def test_in_process_and_multi_process_reports_are_equal(self):
        self.assertEqual(self.ip_run.returncode, 0, self.ip_run.stderr)
        self.assertEqual(self.mp_run.returncode, 0, self.mp_run.stderr)
        ip, mp = self.report(self.ip), self.report(self.mp)
        self.assertEqual(ip["mode"], "in-process")
        self.assertEqual(mp["mode"], "multi-process")
        self.assertEqual(len(mp["plan_steps"]), 2)  # +z at 0 s, -x at the end of the first segment
        self.assertEqual(mp["frames"]["published"], 362)  # ticks 0..361 of a 12 s budget at 30 Hz
        self.assertEqual(mp["frames"]["dropped"], 0)
        self.assertEqual(data_path(ip), data_path(mp))
        # The multi-process run was recorded, every service in its own process.
        manifest = json.load(open(os.path.join(self.mp, "run", "manifest.json")))
        names = json.dumps(manifest)
        for service in ("camera", "hand", "tracker", "fusion", "planner", "logger"):
            self.assertIn(service, names)
        self.assertGreater(os.path.getsize(self.log), 10_000_000)

    def replay(self, *args):
        out = tempfile.mkdtemp(dir=self.tmp)
        r = run("aurora-replay", self.log, "--out", out, *args)
        result = json.load(open(os.path.join(out, "replay.json"))) if r.returncode in (0, 1) else None
        return r, result

    def test_replays_reproduce_the_recorded_decisions_and_clouds(self):
        for mode in (["--in-process"], []):
            r, result = self.replay(*mode)
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            self.assertTrue(result["identical"])
            self.assertEqual(result["plans"]["equal"], 2)
            self.assertGreater(result["clouds"]["equal"], 20)
            self.assertEqual(result["clouds"]["equal"], result["clouds"]["recorded"])
            self.assertEqual(result["meshes"]["equal"], 1)

    def test_a_replay_with_another_planner_is_caught(self):
        configs = os.path.join(self.tmp, "other-config")
        shutil.copytree(os.path.join(self.mp, "run", "config"), configs)
        path = os.path.join(configs, "planner.pbtxt")
        text = open(path).read().replace('strategy: "fixed"', 'strategy: "y"')
        open(path, "w").write(text)
        r, result = self.replay("--in-process", "--config-dir", configs)
        self.assertEqual(r.returncode, 1, r.stdout + r.stderr)
        self.assertFalse(result["identical"])
        self.assertIn("plan 0: ", result["plans"]["first_difference"])
        self.assertIn("action +z vs -y", result["plans"]["first_difference"])

    def test_bad_logs_are_refused_before_anything_runs(self):
        out = os.path.join(self.tmp, "refused")
        missing = run("aurora-replay", os.path.join(self.tmp, "nope.lcmlog"), "--out", out)
        self.assertEqual(missing.returncode, 2)
        self.assertIn("no such log file", missing.stderr)
        text = os.path.join(self.tmp, "text.lcmlog")
        open(text, "w").write("this is not a log\n" * 10)
        garbage = run("aurora-replay", text, "--out", out)
        self.assertEqual(garbage.returncode, 2)
        self.assertIn("not an LCM log", garbage.stderr)
        cut = os.path.join(self.tmp, "cut", "session.lcmlog")
        os.makedirs(os.path.dirname(cut))
        with open(self.log, "rb") as f, open(cut, "wb") as g:
            g.write(f.read(5_000_000))
        truncated = run("aurora-replay", cut, "--out", out)
        self.assertEqual(truncated.returncode, 2)
        self.assertIn("corrupt or truncated", truncated.stderr)
        self.assertFalse(os.path.exists(os.path.join(out, "replay.json")))

    def test_bad_episodes_are_refused_before_anything_runs(self):
        out = os.path.join(self.tmp, "refused-run")
        unknown = run("aurora-run", "--object", "teapot", "--out", out)
        self.assertEqual(unknown.returncode, 2)
        for name in ("cube", "l_block", "pepper", "cylinder", "cross_block", "corner_block"):
            self.assertIn(name, unknown.stderr)
        self.assertFalse(os.path.exists(os.path.join(out, "run")))
        bad_mesh = os.path.join(self.tmp, "broken.ply")
        open(bad_mesh, "w").write("ply\nformat ascii 1.0\nelement vertex 3\nend_header\n1 2\n")
        unreadable = run("aurora-run", "--object", bad_mesh, "--out", out)
        self.assertEqual(unreadable.returncode, 2)
        self.assertIn("broken.ply", unreadable.stderr)
        unwritable = run("aurora-run", "--object", "cube", "--out", "/proc/aurora-no-such-dir")
        self.assertEqual(unwritable.returncode, 2)
        self.assertIn("cannot write", unwritable.stderr)
        planner = run("aurora-run", "--object", "cube", "--planner", "magic", "--out", out)
        self.assertEqual(planner.returncode, 2)
        self.assertIn("fixed", planner.stderr)


if __name__ == "__main__":
    unittest.main(verbosity=2)
