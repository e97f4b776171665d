#!/usr/bin/env python3
"""Networked: a real-time rig session in which fusion starts late, after the tracker has sent
its first keyframes to nobody (the demo that stalled: the planner waited for fusion forever).
Fusion learns from the poses which keyframes exist, asks the tracker for them, and the
episode completes on exactly the data it should: every plan on the cloud of all keyframes up
to its segment end, no fallback, a mesh at the end.

Args: BIN_DIR. Run it through tests/integration/run_in_netns.sh.
"""
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import unittest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BIN = sys.argv.pop(1) if len(sys.argv) > 1 else os.path.join(ROOT, "build", "bin")
URL = "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=8388608"
FUSION_DELAY_S = 2.5
BUDGET_S = 12


def replace(path, pattern, new):
    with open(path) as f:
        text = f.read()
    text, n = re.subn(pattern, new, text, flags=re.M)
    assert n == 1, (path, pattern)
    with open(path, "w") as f:
        f.write(text)


class LateFusionTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="aurora_late_")
        cfg = os.path.join(cls.tmp, "config")
        shutil.copytree(os.path.join(ROOT, "config"), cfg)
        # The hand starts without waiting for fusion; a short schedule episode.
        replace(os.path.join(cfg, "hand.pbtxt"), r"^start_after:.*$", 'start_after: ["tracker", "planner"]')
        replace(os.path.join(cfg, "planner.pbtxt"), r'^strategy:.*$', 'strategy: "fixed"')
        replace(os.path.join(cfg, "planner.pbtxt"), r"^budget_s:.*$", "budget_s: %d" % BUDGET_S)
        cls.log = os.path.join(cls.tmp, "session.lcmlog")
        logs = open(os.path.join(cls.tmp, "services.log"), "w")
        procs = []

        def start(*cmd):
            procs.append(subprocess.Popen(list(cmd), stdout=logs, stderr=subprocess.STDOUT))

        def service(name):
            start(os.path.join(BIN, "aurora-" + name), "--config", os.path.join(cfg, name + ".pbtxt"),
                  "--lcm-url", URL)

        start("lcm-logger", "--lcm-url=" + URL, "--quiet", cls.log)
        time.sleep(0.5)
        for name in ("tracker", "planner", "camera", "hand"):
            service(name)
        time.sleep(FUSION_DELAY_S)  # the first keyframes are gone by now
        service("fusion")
        # The episode (12 s) and its mesh (a few s), with margin.
        deadline = time.time() + BUDGET_S + 25
        cls.report_dir = os.path.join(cls.tmp, "report")
        while time.time() < deadline:
            time.sleep(1.0)
            if os.path.getsize(cls.log) > 0 and b"AURORA_MESH" in open(cls.log, "rb").read():
                time.sleep(1.0)
                break
        for p in reversed(procs):
            p.send_signal(signal.SIGINT)
        for p in procs:
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()
        logs.close()
        cls.scored = subprocess.run([os.path.join(BIN, "aurora-run"), "--from-log", cls.log, "--out",
                                     cls.report_dir], capture_output=True, text=True, timeout=120)
        cls.summary = subprocess.run([os.path.join(BIN, "aurora-log-summary"), cls.log],
                                     capture_output=True, text=True, timeout=60).stdout

    @classmethod
    def tearDownClass(cls):
        if not os.environ.get("AURORA_KEEP_TMP"):
            shutil.rmtree(cls.tmp, ignore_errors=True)

    def test_the_episode_completes_on_every_keyframe_without_a_fallback(self):
        self.assertEqual(self.scored.returncode, 0, self.scored.stderr + self.scored.stdout)
        with open(os.path.join(self.report_dir, "report.json")) as f:
            report = json.load(f)
        self.assertTrue(report["mesh_watertight"])
        steps = report["plan_steps"]
        self.assertEqual(len(steps), BUDGET_S // 6, steps)
        self.assertEqual([s["action"] for s in steps], ["+z", "-x"])
        for s in steps:
            self.assertEqual(s["fallback"], "none", s)
            self.assertGreater(s["keyframes_wanted"], 0, s)
            self.assertEqual(s["keyframes_used"], s["keyframes_wanted"], s)
        self.assertGreater(report["pcd_fscore"]["5mm"], 0.9, report["pcd_fscore"])

    def test_fusion_asked_for_the_keyframes_it_missed(self):
        fusion = [l for l in self.summary.splitlines() if l.startswith("fusion")]
        self.assertTrue(fusion, self.summary)
        requested = re.search(r"keyframes_requested=(\d+)", fusion[0])
        self.assertIsNotNone(requested, fusion[0])
        self.assertGreater(int(requested.group(1)), 0, fusion[0])
        tracker = [l for l in self.summary.splitlines() if l.startswith("tracker")]
        resent = re.search(r"keyframes_resent=(\d+)", tracker[0])
        self.assertIsNotNone(resent, tracker[0])
        self.assertGreater(int(resent.group(1)), 0, tracker[0])


if __name__ == "__main__":
    unittest.main(verbosity=2)
