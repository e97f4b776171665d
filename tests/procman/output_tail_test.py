#!/usr/bin/env python3
"""The deputy's reader of its commands' logs for PM_OUTPUT (procman/aurora_launch/output_tail.py),
on files written here: every byte comes back once and in order, no take exceeds its bound,
bytes that are not UTF-8 become U+FFFD, a character split over two writes comes back whole, a
log too far behind is skipped and says so, and one message's text is bounded in all with no
command starved."""
import os
import shutil
import sys
import tempfile
import unittest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "procman"))
from aurora_launch.output_tail import LogTail, batch, utf8_prefix  # noqa: E402


class OutputTailTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="aurora_tail_")

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def path(self, name="cmd.log"):
        return os.path.join(self.tmp, name)

    def append(self, data, name="cmd.log"):
        with open(self.path(name), "ab") as f:
            f.write(data)

    def drain(self, tail, limit):
        """Every take until nothing is left; asserts each is within the limit."""
        pieces = []
        while True:
            text = tail.take(limit)
            self.assertLessEqual(len(text.encode("utf-8")), limit)
            if not text:
                return pieces
            pieces.append(text)

    def test_a_log_written_in_pieces_comes_back_exactly_once(self):
        tail = LogTail("cmd", self.path())
        self.assertEqual(tail.take(), "")          # not started yet: no file, no error
        self.assertIsNone(tail.error)
        got = []
        self.append(b"first line\n")
        got += self.drain(tail, 1024)
        self.append(b"bad \xff\xfe bytes\n")
        got += self.drain(tail, 1024)
        self.append(b"snow \xe2\x98")              # the snowman's last byte comes later
        got += self.drain(tail, 1024)
        self.assertEqual("".join(got), "first line\nbad \ufffd\ufffd bytes\nsnow ")
        self.append(b"\x83 man\nnul \x00 byte\n")
        got += self.drain(tail, 1024)
        self.assertEqual("".join(got), "first line\nbad \ufffd\ufffd bytes\nsnow \u2603 man\n"
                                       "nul \ufffd byte\n")
        self.assertFalse(tail.behind())

    def test_a_burst_larger_than_the_bound_comes_in_bounded_pieces(self):
        burst = b"".join(b"burst %05d %s\n" % (i, b"x" * 70) for i in range(3000))
        self.append(burst)
        tail = LogTail("cmd", self.path())
        pieces = self.drain(tail, 32 * 1024)
        self.assertEqual("".join(pieces).encode("utf-8"), burst)
        self.assertEqual(len(pieces), -(-len(burst) // (32 * 1024)))

    def test_replacement_characters_do_not_break_the_bound(self):
        # 40 KB of bytes that are not UTF-8: 3 bytes of U+FFFD each once decoded.
        self.append(b"\xff" * 40960)
        tail = LogTail("cmd", self.path())
        pieces = self.drain(tail, 32 * 1024)
        self.assertEqual("".join(pieces), "\ufffd" * 40960)
        self.assertGreaterEqual(len(pieces), 4)

    def test_a_cut_never_splits_a_character(self):
        text = "\u00e9\u2603\U0001f600" * 500      # 2-, 3- and 4-byte characters
        data = text.encode("utf-8")
        for limit in (5, 7, 1000):
            head, rest = utf8_prefix(data, limit)
            self.assertLessEqual(len(head), limit)
            self.assertEqual(head.decode("utf-8") + rest.decode("utf-8"), text)
        self.append(data)
        self.assertEqual("".join(self.drain(LogTail("cmd", self.path()), 10)), text)

    def test_a_log_too_far_behind_is_skipped_to_its_latest_lines_and_says_so(self):
        tail = LogTail("cmd", self.path(), max_backlog=1000, keep=100)
        self.append(b"kept\n")
        self.assertEqual(tail.take(), "kept\n")
        lines = [b"line %04d %s\n" % (i, b"y" * 20) for i in range(200)]   # 31 bytes each
        self.append(b"".join(lines))
        text = tail.take()
        note, _, rest = text.partition("]\n")
        # From the first line that starts within the last 100 bytes: the last 3 lines whole.
        self.assertEqual(rest.encode(), b"".join(lines[-3:]))
        self.assertIn(f"{31 * 197} bytes of output skipped", note)
        self.assertEqual(tail.skipped_bytes, 31 * 197)
        self.append(b"after the skip\n")
        self.assertEqual(tail.take(), "after the skip\n")

    def test_an_unreadable_log_is_an_error_not_a_crash(self):
        os.mkdir(self.path("dir.log"))
        tail = LogTail("cmd", self.path("dir.log"))
        self.assertEqual(tail.take(), "")
        self.assertIn("dir.log", tail.error)

    def test_one_message_is_bounded_in_all_and_no_command_starves(self):
        tails = []
        for name in ("a", "b", "c", "d", "e"):
            self.append(name.encode() * 100000, f"{name}.log")
            tails.append(LogTail(name, self.path(f"{name}.log")))
        served_first = []
        received = {t.command_id: 0 for t in tails}
        for start in range(30):
            pieces = batch(tails, start % len(tails), per_command=32 * 1024,
                           per_message=80 * 1024)
            sizes = [len(text.encode()) for _, text in pieces]
            self.assertLessEqual(sum(sizes), 80 * 1024)
            self.assertTrue(all(size <= 32 * 1024 for size in sizes))
            for command_id, text in pieces:
                self.assertEqual(set(text), {command_id})
                received[command_id] += len(text)
            if pieces:
                served_first.append(pieces[0][0])
        self.assertEqual(received, {t.command_id: 100000 for t in tails})
        self.assertEqual(set(served_first[:5]), {"a", "b", "c", "d", "e"})


if __name__ == "__main__":
    unittest.main(verbosity=2)
