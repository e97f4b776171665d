#!/usr/bin/env python3
"""Faults: fusion is killed with SIGKILL in the middle of a real-time episode and started again
half a second later, as a launcher's respawn does. The new process begins empty; the poses
tell it which keyframes exist, it asks the tracker's pool for every one of them, and the
episode completes on all of them: the same plans as the unfaulted run, every plan on the cloud
of all keyframes up to its segment end, F@5 within 5 % of the unfaulted run. The planner is
killed the same way in a second faulted run and carries on from its checkpoint. The tracker,
the hand and the camera are killed in three more runs and take their checkpoints back
($AURORA_RUN_DIR/{tracker,hand,camera}_state.pbtxt, the tracker's keyframes in
tracker_keyframes/): keyframe ids go on and fusion, itself killed after the tracker came back,
gets every keyframe made before the tracker's kill from the new tracker; the sim hand's object
goes on from where it was (no jump back to its start) and its segment runs to its end; the
camera's frame numbers go on (a gap, not a new stream).

Args: BIN_DIR. Run it through tests/integration/run_in_netns.sh.
"""
import math
import os
import sys
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from rig_session import ROOT, Session  # noqa: E402

BIN = sys.argv.pop(1) if len(sys.argv) > 1 else os.path.join(ROOT, "build", "bin")


class KilledFusionTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.clean = Session(BIN, budget_s=12).run()
        cls.faulted = Session(BIN, budget_s=12, kills={"fusion": (8.0, 0.5)}).run()
        cls.planner_killed = Session(BIN, budget_s=12, kills={"planner": (4.0, 0.5)}).run()
        # The tracker killed in the second segment; fusion killed after the new tracker is up,
        # so that it must ask the new tracker for the keyframes the old one made.
        cls.tracker_killed = Session(BIN, budget_s=12,
                                     kills={"tracker": (6.5, 0.5), "fusion": (8.5, 0.5)}).run()
        cls.hand_killed = Session(BIN, budget_s=12, kills={"hand": (4.0, 0.5)}).run()
        cls.camera_killed = Session(BIN, budget_s=12, kills={"camera": (5.0, 0.5)}).run()

    @classmethod
    def tearDownClass(cls):
        for s in (cls.clean, cls.faulted, cls.planner_killed, cls.tracker_killed, cls.hand_killed,
                  cls.camera_killed):
            s.cleanup()

    def assert_completes_like_the_clean_run(self, s, what, every_keyframe=True):
        """The schedule's two segments (a third at the budget's edge, when the second ended a
        tick short of 12 s on the hand's clock, is what the planner's min_remaining_s stops),
        no fallback, a closed mesh, nothing refused, PCD F@5 within 5 % of the clean run; with
        `every_keyframe`, every plan on all the keyframes it wanted and fusion through every
        keyframe the tracker made."""
        self.assertEqual(s.scored.returncode, 0, s.scored.stderr + s.scored.stdout)
        report = s.report()
        self.assertTrue(report["mesh_watertight"])
        steps = report["plan_steps"]
        self.assertEqual([st["action"] for st in steps], ["+z", "-x"], steps)
        for st in steps:
            self.assertEqual(st["fallback"], "none", st)
            if every_keyframe:
                self.assertEqual(st["keyframes_used"], st["keyframes_wanted"], st)
        self.assertEqual(s.counter("hand", "commands_refused"), 0, s.summary)
        if every_keyframe:
            self.assertEqual(s.counter("fusion", "keyframes_through"),
                             s.counter("tracker", "keyframes"), s.summary)
        clean = self.clean.report()["pcd_fscore"]["5mm"]
        faulted = report["pcd_fscore"]["5mm"]
        print("PCD F@5 unfaulted %.4f, %s: %.4f (%.1f %%)"
              % (clean, what, faulted, 100 * faulted / clean))
        self.assertGreaterEqual(faulted, 0.95 * clean)

    def test_a_killed_tracker_keeps_its_keyframes(self):
        s = self.tracker_killed
        self.assertEqual([k[0] for k in s.killed], ["tracker", "fusion"], s.killed)
        self.assert_completes_like_the_clean_run(
            s, "tracker killed at %.1f s, fusion at %.1f s" % (s.killed[0][1], s.killed[1][1]))
        self.assertEqual(s.counter("tracker", "restored_from_checkpoint"), 1, s.summary)
        restored = s.counter("tracker", "keyframes_restored")
        self.assertGreater(restored, 10, s.summary)  # ~2 keyframes/s for 6.5 s
        # The respawned fusion asked for everything; the new tracker had every id asked for,
        # those made before its restart included.
        self.assertGreaterEqual(s.counter("tracker", "keyframes_resent"), restored, s.summary)
        self.assertEqual(s.counter("tracker", "keyframe_ids_not_in_pool"), 0, s.summary)

    def test_a_killed_hand_goes_on_from_where_the_object_was(self):
        s = self.hand_killed
        self.assertEqual([k[0] for k in s.killed], ["hand"], s.killed)
        self.assert_completes_like_the_clean_run(s, "hand killed at %.1f s" % s.killed[0][1])
        self.assertEqual(s.counter("hand", "restored_from_checkpoint"), 1, s.summary)
        poses = s.object_poses()
        self.assertGreater(len(poses), 300)  # 30 Hz for ~13 s
        # The largest rotation between consecutive hand states (the kill's gap included):
        # ~1 deg a tick at 30 deg/s and 30 Hz, a few more at a slip. The sim is seeded and
        # the hand takes its slip stream back, so the clean run's largest step is the bound;
        # a restart from the start pose would jump by the ~120 deg turned by then.
        def largest_step(poses):
            worst, at = 0.0, None
            for (t0, _, q0, _), (t1, _, q1, _) in zip(poses, poses[1:]):
                dot = min(1.0, abs(sum(a * b for a, b in zip(q0, q1))))
                angle = math.degrees(2 * math.acos(dot))
                if angle > worst:
                    worst, at = angle, (t1 - t0) * 1e-6
            return worst, at

        worst, at = largest_step(poses)
        clean, _ = largest_step(self.clean.object_poses())
        gap = max((t1 - t0) * 1e-6 for (t0, *_), (t1, *_) in zip(poses, poses[1:]))
        print("hand killed: largest object rotation between consecutive hand states %.2f deg "
              "(over %.2f s; unfaulted %.2f deg); longest gap %.2f s" % (worst, at, clean, gap))
        self.assertGreater(gap, 0.5)  # the time it was down
        self.assertLess(worst, clean + 0.5)
        # The hand's state numbers went on (one stream), with a gap for the time down.
        seqs = [p[1] for p in poses]
        self.assertEqual(seqs, sorted(seqs))

    def test_a_killed_camera_goes_on_with_its_stream(self):
        s = self.camera_killed
        self.assertEqual([k[0] for k in s.killed], ["camera"], s.killed)
        self.assert_completes_like_the_clean_run(s, "camera killed at %.1f s" % s.killed[0][1])
        self.assertEqual(s.counter("camera", "restored_from_checkpoint"), 1, s.summary)
        # The tracker saw a gap (the frames of the time down), not a new stream.
        self.assertEqual(s.counter("tracker", "source_restarts"), 0, s.summary)
        self.assertGreater(s.counter("tracker", "frames_missing"), 10, s.summary)

    def test_a_killed_planner_carries_on_with_its_episode(self):
        # Killed 4 s into the first segment, respawned 0.5 s later: it reads its checkpoint
        # ($AURORA_RUN_DIR/planner_state.pbtxt), sees the hand executing its last command,
        # plans the second segment at the first one's end and ends the episode at the budget,
        # under the same command session (the hand refuses nothing).
        s = self.planner_killed
        self.assertEqual([k[0] for k in s.killed], ["planner"], s.killed)
        self.assert_completes_like_the_clean_run(s, "planner killed at %.1f s" % s.killed[0][1],
                                                 every_keyframe=False)
        self.assertEqual(s.counter("planner", "restored_from_checkpoint"), 1, s.summary)

    def test_fusion_was_killed_mid_episode(self):
        self.assertEqual(len(self.faulted.killed), 1, self.faulted.killed)

    def test_the_episode_completes_on_every_keyframe(self):
        # The respawned fusion integrated every keyframe the tracker made, having asked for
        # those it missed; PCD F@5 within 5 % of the unfaulted run.
        s = self.faulted
        self.assert_completes_like_the_clean_run(s, "fusion killed at %.1f s" % s.killed[0][1])
        self.assertGreater(s.counter("fusion", "keyframes_requested") or 0, 0, s.summary)

    def test_the_unfaulted_run_reconstructs_the_object(self):
        self.assertEqual(self.clean.scored.returncode, 0, self.clean.scored.stderr)
        self.assertGreater(self.clean.report()["pcd_fscore"]["5mm"], 0.9)


if __name__ == "__main__":
    unittest.main(verbosity=2)
