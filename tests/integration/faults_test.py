#!/usr/bin/env python3
"""Faults: the same real-time episode (11 s, fixed schedule: two segments of 6 s, so a start
shifted by a lost first hand state cannot add a third) clean, with 10 % of the messages
dropped on every channel of every service, and with 1 % dropped + 1 % duplicated + 1 %
reordered (AURORA_FAULTS, seeded). Each faulted episode must complete with a closed mesh and
its PCD F@5 within 5 % of the clean run's and the same number of distinct commands (resends
not counted); the recoveries it
needed are counted. (Plan records themselves may be lost on the way to the logger: the count of
commands comes from the planner's own status.)

Args: BIN_DIR. Run it through tests/integration/run_in_netns.sh.
"""
import os
import sys
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from rig_session import ROOT, Session  # noqa: E402

BIN = sys.argv.pop(1) if len(sys.argv) > 1 else os.path.join(ROOT, "build", "bin")
BUDGET_S = 11
FAULTS = {
    "drop10": "drop=0.10,seed=11",
    "mixed1": "drop=0.01,duplicate=0.01,reorder=0.01,seed=12",
}


class FaultsTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.clean = Session(BIN, budget_s=BUDGET_S).run()
        cls.faulted = {k: Session(BIN, budget_s=BUDGET_S, env={"AURORA_FAULTS": v}).run()
                       for k, v in FAULTS.items()}
        for name, s in [("clean", cls.clean)] + list(cls.faulted.items()):
            line = "%-7s " % name
            if s.scored.returncode == 0:
                r = s.report()
                line += "PCD F@5 %.4f, mesh closed %s, plans %s" % (
                    r["pcd_fscore"]["5mm"], r["mesh_watertight"],
                    [(p["action"], p["fallback"]) for p in r["plan_steps"]])
            else:
                line += "no report: " + s.scored.stderr.strip()
            for svc, counter in [("planner", "commands"), ("fusion", "keyframes_requested"), ("tracker", "keyframes_resent"),
                                 ("planner", "commands_resent"), ("planner", "cloud_requests"),
                                 ("planner", "stops_resent"), ("planner", "fallback_plans"),
                                 ("fusion", "keyframes_duplicate")]:
                line += ", %s.%s=%s" % (svc, counter, s.counter(svc, counter))
            print(line, file=sys.stderr)

    @classmethod
    def tearDownClass(cls):
        for s in [cls.clean] + list(cls.faulted.values()):
            s.cleanup()

    @staticmethod
    def distinct_commands(s):
        # (An episode STOP repeated is an episode_control_t, not a command: not in either.)
        return (s.counter("planner", "commands") or 0) - (s.counter("planner", "commands_resent") or 0)

    def check(self, name):
        self.assertEqual(self.clean.scored.returncode, 0, self.clean.scored.stderr)
        s = self.faulted[name]
        self.assertEqual(s.scored.returncode, 0, s.scored.stderr + s.summary)
        r, c = s.report(), self.clean.report()
        self.assertTrue(r["mesh_watertight"], name)
        # Distinct commands: a command resent because its acknowledgement was lost is the same
        # decision, so the resends are taken off the published count.
        self.assertEqual(self.distinct_commands(s), self.distinct_commands(self.clean), s.summary)
        self.assertGreaterEqual(r["pcd_fscore"]["5mm"], 0.95 * c["pcd_fscore"]["5mm"],
                                (r["pcd_fscore"], c["pcd_fscore"]))
        return s

    def test_ten_percent_dropped_on_every_channel(self):
        s = self.check("drop10")
        # Messages were lost, and something was recovered. (Each channel has its own seeded
        # stream of faults, so the k-th keyframe meets the same fate in every run: with seed 1
        # some of the ~36 keyframes are dropped and asked for again. With one stream for all
        # channels it depended on the frames' timing, and one run in ~40 lost none.)
        self.assertGreater(s.counter("tracker", "frames_missing") or 0, 0, s.summary)
        recovered = sum(s.counter(svc, c) or 0 for svc, c in [
            ("fusion", "keyframes_requested"), ("planner", "commands_resent"), ("planner", "cloud_requests"),
            ("planner", "stops_resent"), ("fusion", "clouds_resent"), ("fusion", "meshes_resent")])
        self.assertGreater(recovered, 0, s.summary)
        self.assertEqual(s.counter("fusion", "keyframes_through"), s.counter("tracker", "keyframes"), s.summary)

    def test_one_percent_dropped_duplicated_and_reordered(self):
        self.check("mixed1")


if __name__ == "__main__":
    unittest.main(verbosity=2)
