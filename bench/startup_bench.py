#!/usr/bin/env python3
"""./aurora bench startup [--runs N] [--seed S] [--max-delay-s D]: start-up in any order.

Runs N short real-time sessions (every service a process over UDP multicast, the shipped
configs with a 11 s fixed-schedule episode, the hand waiting for the pipeline's heartbeats as
in the demo). In each, every service's start is delayed at random in [0, D] s, in a shuffled
order (seeded). A run completes when its episode ends with a mesh. Prints one line per run,
then one JSON line: {"bench": "startup", "runs": N, "completed": M, ...}.
"""
import argparse
import json
import os
import random
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tests", "integration"))
from rig_session import SERVICES, Session  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--max-delay-s", type=float, default=5.0)
    ap.add_argument("--bin", default=os.environ.get("AURORA_BIN", os.path.join(ROOT, "build", "bin")))
    args = ap.parse_args()
    if args.runs < 1 or args.max_delay_s < 0:
        ap.error("--runs must be >= 1 and --max-delay-s >= 0")
    rng = random.Random(args.seed)
    results = []
    for k in range(args.runs):
        order = list(SERVICES)
        rng.shuffle(order)
        late = {name: round(rng.uniform(0, args.max_delay_s), 2) for name in order}
        t0 = time.time()
        s = Session(args.bin, budget_s=11, late=late, hand_waits_for=("tracker", "fusion", "planner")).run()
        wall = time.time() - t0
        ok = s.scored.returncode == 0
        r = s.report() if ok else {}
        # Completed: the episode ended and fusion's mesh is in the recording.
        done = ok and any(line.startswith("AURORA_MESH ") for line in s.summary.splitlines())
        fallbacks = sum(1 for p in r.get("plan_steps", []) if p.get("fallback") != "none")
        row = {"run": k, "delays_s": late, "completed": bool(done), "wall_s": round(wall, 1),
               "pcd_f5": r.get("pcd_fscore", {}).get("5mm"), "plans": len(r.get("plan_steps", [])),
               "fallback_plans": fallbacks,
               "keyframes_requested": s.counter("fusion", "keyframes_requested"),
               "commands_resent": s.counter("planner", "commands_resent")}
        results.append(row)
        print("run %2d  %s  %s  F@5 %s  plans %d (fallback %d)  keyframes asked again %s  %.0f s" % (
            k, "completed" if done else "FAILED   ",
            " ".join("%s+%.1f" % (n[:3], late[n]) for n in sorted(late, key=late.get)),
            row["pcd_f5"], row["plans"], fallbacks, row["keyframes_requested"], wall), flush=True)
        if not done:
            print("  " + (s.scored.stderr.strip() or "no report").replace("\n", "\n  "), flush=True)
        s.cleanup()
    completed = sum(r["completed"] for r in results)
    f5 = [r["pcd_f5"] for r in results if r["pcd_f5"] is not None]
    print(json.dumps({"bench": "startup", "runs": len(results), "completed": completed,
                      "seed": args.seed, "max_delay_s": args.max_delay_s,
                      "pcd_f5_min": min(f5) if f5 else None,
                      "fallback_plans": sum(r["fallback_plans"] for r in results),
                      "results": results}))
    return 0 if completed == len(results) else 1


if __name__ == "__main__":
    sys.exit(main())
