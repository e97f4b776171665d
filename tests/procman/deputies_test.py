#!/usr/bin/env python3
"""aurora-launch's sheriff and deputy roles, over real LCM (udpm on this namespace's loopback):
orders out on PM_ORDERS and reports back on PM_INFO in procman's own message types (their
fingerprints are procman's), each command run by the deputy its .pmd names with the exec
expanded in that deputy's environment, a respawn on the deputy seen by the sheriff, a deputy
that never reports named within the timeout, a deputy whose sheriff is gone keeps its commands
running and says so (then a new sheriff takes them over without a restart), a second deputy of
the same name refused; what a command prints on its deputy reaches the sheriff's run folder on
PM_OUTPUT, every line in order, in messages of bounded size. Args: [BIN_DIR] (unused). Run
through tests/integration/run_in_netns.sh."""
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import unittest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
LAUNCH = os.path.join(ROOT, "procman", "aurora-launch")
URL = "udpm://239.255.76.67:7671?ttl=0"
if len(sys.argv) > 1 and os.path.isdir(sys.argv[1]):
    sys.argv.pop(1)   # BIN_DIR, as aurora_netns_py_test passes it: not needed here
sys.path.insert(0, os.path.join(ROOT, "procman"))
from aurora_launch import bus  # noqa: E402

# Fingerprints of procman's types (lcm-gen on github.com/ashuang/procman's lcmtypes/*.lcm).
PROCMAN_FINGERPRINTS = {
    "orders_t": "d343f45b171ab855", "deputy_info_t": "8876aeb040efd01f",
    "cmd_t": "2277f449a855d330", "cmd_desired_t": "b2a6c7a09ba54539",
    "cmd_status_t": "a8e0208786cf86e3", "discovery_t": "b1c83182bed74b95",
    "output_t": "8efa5caf5da01eb3"}

PMD = """
group "left" {
    cmd "sleeper" {
        exec = "sh -c 'echo side=${SIDE} run=${AURORA_RUN_DIR}; exec sleep 120'";
        deputy = "alpha";
        auto_respawn = "false";
        stop_signal = 15;
        stop_time_allowed = 2;
    }
    cmd "flaky" {
        exec = "sh -c 'sleep 0.3; exit 3'";
        deputy = "alpha";
        auto_respawn = "true";
        stop_signal = 15;
        stop_time_allowed = 2;
    }
}
group "right" {
    cmd "echoer" {
        exec = "sh -c 'echo side=${SIDE}; exec sleep 120'";
        deputy = "beta";
        auto_respawn = "false";
        stop_signal = 2;
        stop_time_allowed = 2;
    }
}
script "go" {
    start group "left" wait "running";
    start group "right" wait "running";
}
script "ghost" {
    start cmd "echoer" wait "running";
}
"""


# A command that prints known lines, bytes that are not UTF-8, a character split over two
# writes and a burst larger than one PM_OUTPUT message may carry, then waits to be stopped.
TALKER = r"""
import sys, time
out = sys.stdout.buffer
for i in range(50):
    out.write(b"line %03d of the talker\n" % i)
out.flush()
sys.stderr.write("a line on stderr\n")
sys.stderr.flush()
out.write(b"bad bytes \xff\xfe here\n")
out.write(b"snow \xe2\x98")
out.flush()
time.sleep(0.4)
out.write(b"\x83 man\n")
out.write(b"".join(b"burst %05d %s\n" % (i, b"x" * 80) for i in range(3000)))
out.write(b"done\n")
out.flush()
time.sleep(120)
"""
TALKER_LINES = ([f"line {i:03d} of the talker" for i in range(50)]
                + ["a line on stderr", "bad bytes \ufffd\ufffd here", "snow \u2603 man"]
                + [f"burst {i:05d} {'x' * 80}" for i in range(3000)] + ["done"])
PER_COMMAND_BOUND, PER_MESSAGE_BOUND = 32 * 1024, 128 * 1024


def pid_alive(pid):
    try:
        with open(f"/proc/{pid}/stat", "rb") as f:
            return f.read().rsplit(b")", 1)[1].split()[0] not in (b"Z", b"X")
    except OSError:
        return False


class DeputiesTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="aurora_deputies_")
        self.pmd = os.path.join(self.tmp, "two.pmd")
        with open(self.pmd, "w") as f:
            f.write(PMD)
        self.procs = []

    def tearDown(self):
        for p in self.procs:
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
                try:
                    p.wait(timeout=15)
                except subprocess.TimeoutExpired:
                    p.kill()
                    p.wait()
        if not os.environ.get("AURORA_KEEP_TMP"):
            shutil.rmtree(self.tmp, ignore_errors=True)

    def deputy(self, name, side, *extra):
        with open(os.path.join(self.tmp, f"{name}.out"), "a") as out:
            p = subprocess.Popen([LAUNCH, "--deputy", name, "--lcm-url", URL, "--run-dir",
                                  os.path.join(self.tmp, name), *extra],
                                 stdout=out, stderr=subprocess.STDOUT,
                                 env=dict(os.environ, SIDE=side))
        self.procs.append(p)
        return p

    def sheriff(self, script, run_dir, *extra, timeout=60):
        return subprocess.run([LAUNCH, self.pmd, "--sheriff", "--script", script, "--lcm-url",
                               URL, "--run-dir", os.path.join(self.tmp, run_dir), *extra],
                              capture_output=True, text=True, timeout=timeout)

    def stop(self, p):
        p.send_signal(signal.SIGINT)
        return p.wait(timeout=20)

    def manifest(self, name):
        with open(os.path.join(self.tmp, name, "manifest.json")) as f:
            return json.load(f)

    def sheriff_copy(self, run_dir, deputy, log):
        path = os.path.join(self.tmp, run_dir, "deputies", deputy, log)
        return self.text(path) if os.path.exists(path) else ""

    def text(self, *parts):
        with open(os.path.join(self.tmp, *parts)) as f:
            return f.read()

    def test_the_message_types_are_procmans(self):
        types = bus.load_types()
        for name, fingerprint in PROCMAN_FINGERPRINTS.items():
            self.assertEqual(getattr(types, name)._get_packed_fingerprint().hex(), fingerprint,
                             name)

    def test_each_command_runs_on_its_deputy_and_is_reported_back(self):
        alpha, beta = self.deputy("alpha", "A"), self.deputy("beta", "B")
        time.sleep(1.0)  # the deputies' discovery (0.5 s)
        r = self.sheriff("go", "sheriff", "--duration", "4")
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertEqual(self.stop(alpha), 0, self.text("alpha.out"))
        self.assertEqual(self.stop(beta), 0, self.text("beta.out"))
        # Expanded on the deputy, in its environment and its run folder.
        self.assertIn("side=A run=" + os.path.join(self.tmp, "alpha"),
                      self.text("alpha", "left.sleeper.log"))
        self.assertIn("side=B", self.text("beta", "right.echoer.log"))
        self.assertFalse(os.path.exists(os.path.join(self.tmp, "beta", "left.sleeper.log")))
        # What each printed, copied to the sheriff's run folder over PM_OUTPUT.
        self.assertIn("side=B", self.text("sheriff", "deputies", "beta", "right.echoer.log"))
        self.assertIn("side=A", self.text("sheriff", "deputies", "alpha", "left.sleeper.log"))
        sheriff, a, b = self.manifest("sheriff"), self.manifest("alpha"), self.manifest("beta")
        self.assertEqual(sheriff["role"], "sheriff")
        # The pids the sheriff reports are the deputies' own.
        self.assertEqual(sheriff["commands"]["left/sleeper"]["pids"],
                         a["commands"]["sleeper"]["pids"])
        self.assertEqual(sheriff["commands"]["right/echoer"]["pids"],
                         b["commands"]["echoer"]["pids"])
        self.assertEqual(len(sheriff["commands"]["left/sleeper"]["pids"]), 1)
        # The flaky command exits with 3 every 0.3 s; the deputy respawns it (0.5 s, 1 s, 2 s
        # back-off) and the sheriff sees each new pid.
        flaky = a["commands"]["flaky"]
        self.assertGreaterEqual(flaky["start_count"], 3, flaky)
        self.assertGreaterEqual(sheriff["commands"]["left/flaky"]["start_count"], 2)
        self.assertTrue(set(sheriff["commands"]["left/flaky"]["pids"]) <= set(flaky["pids"]))
        # Stopped in reverse start order, each with its own stop signal, by its deputy.
        # (flaky may be between two lives: its respawn is cancelled first.)
        self.assertEqual([s["cmd"] for s in sheriff["stop_order"] if s["cmd"] != "left/flaky"],
                         ["right/echoer", "left/sleeper"])
        self.assertIn("left/flaky", [s["cmd"] for s in sheriff["stop_order"]])
        self.assertEqual(a["commands"]["sleeper"]["lives"][-1]["exit_signal"], 15)
        self.assertEqual(b["commands"]["echoer"]["lives"][-1]["exit_signal"], 2)
        self.assertEqual(a["commands"]["sleeper"]["state"], "stopped")
        self.assertGreater(a["counters"]["orders"], 3)   # 1 Hz and on every change
        self.assertGreater(sheriff["counters"]["info_received"], 6)

    def test_what_a_command_prints_reaches_the_sheriff_in_order_and_bounded(self):
        talker = os.path.join(self.tmp, "talker.py")
        with open(talker, "w") as f:
            f.write(TALKER)
        pmd = os.path.join(self.tmp, "talk.pmd")
        with open(pmd, "w") as f:
            f.write('group "chat" {\n    cmd "talker" {\n'
                    f'        exec = "{sys.executable} {talker}";\n'
                    '        deputy = "alpha";\n        stop_signal = 15;\n'
                    '        stop_time_allowed = 2;\n    }\n}\n'
                    'script "talk" {\n    start cmd "talker" wait "running";\n}\n')
        alpha = self.deputy("alpha", "A")
        time.sleep(1.0)
        # A listener of our own beside the sheriff: every PM_OUTPUT message, as sent.
        listener, seen = bus.Bus(URL), []
        types = bus.load_types()
        listener.subscribe(bus.OUTPUT, lambda data: seen.append(types.output_t.decode(data)))
        sheriff = subprocess.Popen([LAUNCH, pmd, "--sheriff", "--script", "talk", "--lcm-url",
                                    URL, "--run-dir", os.path.join(self.tmp, "talk"),
                                    "--duration", "4"],
                                   stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        deadline = time.monotonic() + 40
        while sheriff.poll() is None and time.monotonic() < deadline:
            listener.handle_pending()
            time.sleep(0.005)
        listener.handle_pending()
        listener.close()
        out = sheriff.communicate(timeout=30)[0]
        self.assertEqual(sheriff.returncode, 0, out)
        self.assertEqual(self.stop(alpha), 0, self.text("alpha.out"))
        with open(os.path.join(self.tmp, "alpha", "chat.talker.log"), "rb") as f:
            on_deputy = f.read()
        copy = self.text("talk", "deputies", "alpha", "chat.talker.log")
        # The sheriff's copy is the deputy's log (its start and exit lines included), with
        # the bytes that are not UTF-8 replaced; the talker's own lines all there, in order.
        self.assertEqual(copy, on_deputy.decode("utf-8", "replace"))
        self.assertEqual([line for line in copy.splitlines() if not line.startswith("# [")],
                         TALKER_LINES)
        self.assertRegex(copy.splitlines()[-1], r"^# \[.*\] exit signal 15 ")
        # No message over the bound, the burst over several messages.
        talks = [(m, m.text[m.command_ids.index("talker")]) for m in seen
                 if m.deputy_id == "alpha" and "talker" in m.command_ids]
        sizes = [len(text.encode("utf-8")) for _, text in talks]
        self.assertLessEqual(max(sizes), PER_COMMAND_BOUND)
        self.assertTrue(all(sum(len(t.encode("utf-8")) for t in m.text) <= PER_MESSAGE_BOUND
                            for m, _ in talks))
        self.assertGreaterEqual(len(talks), -(-len(copy.encode("utf-8")) // PER_COMMAND_BOUND))
        self.assertEqual("".join(text for _, text in talks), copy)
        manifest = self.manifest("talk")["remote_output"]
        self.assertEqual(manifest["commands"]["chat/talker"],
                         {"deputy": "alpha", "file": "deputies/alpha/chat.talker.log",
                          "bytes": len(copy.encode("utf-8")), "messages": len(talks)})
        counters = self.manifest("alpha")["counters"]
        self.assertLessEqual(counters["output_max_text_bytes"], PER_COMMAND_BOUND)
        self.assertEqual(counters["output_skipped_bytes"], 0)

    def test_a_deputy_that_never_reports_is_named(self):
        alpha = self.deputy("alpha", "A")   # no beta
        time.sleep(1.0)
        t0 = time.monotonic()
        r = self.sheriff("ghost", "sheriff-ghost", "--deputy-timeout", "2", timeout=30)
        took = time.monotonic() - t0
        self.assertEqual(r.returncode, 1, r.stdout + r.stderr)
        self.assertIn('deputy "beta" has not reported on PM_INFO within 2 s', r.stderr)
        self.assertIn("right/echoer", r.stderr)
        self.assertLess(took, 10.0)
        self.assertEqual(self.stop(alpha), 0)
        self.assertEqual(self.manifest("sheriff-ghost")["commands"]["right/echoer"]["state"],
                         "failed")

    def test_a_deputy_without_its_sheriff_keeps_its_commands_running(self):
        alpha, beta = self.deputy("alpha", "A", "--sheriff-timeout", "2"), self.deputy("beta", "B")
        time.sleep(1.0)
        sheriff = subprocess.Popen([LAUNCH, self.pmd, "--sheriff", "--script", "go", "--lcm-url",
                                    URL, "--run-dir", os.path.join(self.tmp, "lost")],
                                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        deadline = time.time() + 20
        while time.time() < deadline and "start right/echoer" not in self.text("beta.out"):
            time.sleep(0.1)
        self.assertIn("start right/echoer", self.text("beta.out"))
        sheriff.kill()   # SIGKILL: no stop orders, no goodbye
        sheriff.wait()
        time.sleep(3.5)
        out = self.text("alpha.out")
        self.assertRegex(out, r'no orders from sheriff "[^"]+" for 2\.\d s: keeping 2 '
                              r"command\(s\) running as last ordered")
        pid = self.manifest("alpha")["commands"]["sleeper"]["pids"][-1]
        self.assertTrue(pid_alive(pid))
        events = self.manifest("alpha")["sheriff_events"]
        self.assertEqual(events[-1]["event"], "sheriff lost", events)
        # A new sheriff takes the running commands over: same pid, no restart.
        r = self.sheriff("go", "second", "--duration", "2")
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertIn("taken over", r.stdout)
        # The new sheriff hears the deputy's note, and only what was printed after its start.
        self.assertIn('orders from sheriff "', self.text("second", "deputies", "alpha",
                                                         "deputy-notes.txt"))
        self.assertNotIn("side=A", self.sheriff_copy("second", "alpha", "left.sleeper.log"))
        self.assertEqual(self.manifest("second")["commands"]["left/sleeper"]["pids"], [pid])
        self.assertEqual(self.stop(alpha), 0)
        self.assertEqual(self.stop(beta), 0)
        a = self.manifest("alpha")
        self.assertEqual(a["commands"]["sleeper"]["start_count"], 1)
        self.assertIn("sheriff back", [e["event"] for e in a["sheriff_events"]])

    def test_a_second_deputy_of_the_same_name_is_refused(self):
        first = self.deputy("alpha", "A")
        time.sleep(1.0)
        second = subprocess.run([LAUNCH, "--deputy", "alpha", "--lcm-url", URL, "--run-dir",
                                 os.path.join(self.tmp, "alpha2")],
                                capture_output=True, text=True, timeout=20)
        self.assertEqual(second.returncode, 1, second.stdout + second.stderr)
        self.assertIn('another deputy "alpha"', second.stderr)
        self.assertEqual(self.stop(first), 0)

    def test_bad_command_lines_are_refused(self):
        for args, words in ((["--deputy", "alpha", self.pmd], "no FILE.pmd"),
                            (["--deputy", "a b"], "letters, digits"),
                            ([], "FILE.pmd is required")):
            r = subprocess.run([LAUNCH, *args], capture_output=True, text=True, timeout=20)
            self.assertEqual(r.returncode, 2, r.stderr)
            self.assertIn(words, r.stderr)
        nodeputy = os.path.join(self.tmp, "nodeputy.pmd")
        with open(nodeputy, "w") as f:
            f.write('cmd "x" {\n    exec = "sleep 10";\n}\n')
        r = subprocess.run([LAUNCH, nodeputy, "--sheriff", "--lcm-url", URL],
                           capture_output=True, text=True, timeout=20)
        self.assertEqual(r.returncode, 2, r.stderr)
        self.assertIn(nodeputy + ':1: cmd "x" names no deputy', r.stderr)


if __name__ == "__main__":
    unittest.main(verbosity=2)
