#!/usr/bin/env python3
"""Networked: a real-time rig session in which fusion starts late, after the tracker has sent
its first keyframes to nobody (the demo that stalled: the planner waited for fusion forever).
Fusion learns from the poses which keyframes exist, asks the tracker for them, and the
episode completes on exactly the data it should: every plan on the cloud of all keyframes up
to its segment end, no fallback, a mesh at the end.

Args: BIN_DIR. Run it through tests/integration/run_in_netns.sh.
"""
import os
import sys
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from rig_session import ROOT, Session  # noqa: E402

BIN = sys.argv.pop(1) if len(sys.argv) > 1 else os.path.join(ROOT, "build", "bin")


class LateFusionTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.s = Session(BIN, budget_s=12, late={"fusion": 2.5}).run()

    @classmethod
    def tearDownClass(cls):
        cls.s.cleanup()

    def test_the_episode_completes_on_every_keyframe_without_a_fallback(self):
        self.assertEqual(self.s.scored.returncode, 0, self.s.scored.stderr + self.s.scored.stdout)
        report = self.s.report()
        self.assertTrue(report["mesh_watertight"])
        steps = report["plan_steps"]
        self.assertEqual([st["action"] for st in steps], ["+z", "-x"], steps)
        for st in steps:
            self.assertEqual(st["fallback"], "none", st)
            self.assertGreater(st["keyframes_wanted"], 0, st)
            self.assertEqual(st["keyframes_used"], st["keyframes_wanted"], st)
        self.assertGreater(report["pcd_fscore"]["5mm"], 0.9, report["pcd_fscore"])

    def test_fusion_asked_for_the_keyframes_it_missed(self):
        self.assertGreater(self.s.counter("fusion", "keyframes_requested") or 0, 0, self.s.summary)
        self.assertGreater(self.s.counter("tracker", "keyframes_resent") or 0, 0, self.s.summary)
        self.assertEqual(self.s.counter("fusion", "keyframes_through"), self.s.counter("tracker", "keyframes"),
                         self.s.summary)


if __name__ == "__main__":
    unittest.main(verbosity=2)
