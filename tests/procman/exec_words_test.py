#!/usr/bin/env python3
"""Tests of procman/aurora_launch/exec_words.py: exec strings into argv and env.

Run from the repository root:  python3 tests/procman/exec_words_test.py
"""

import sys
import unittest
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "procman"))

from aurora_launch import exec_words, pmd  # noqa: E402  (needs the path above)
from aurora_launch.refused import Refused  # noqa: E402

PATH = "inline.pmd"
VARIABLES = {"BIN": "/opt/bin", "URL": "udpm://x?ttl=0"}


def command(exec_str):
    text = 'group "g" {\n  cmd "x" {\n    exec = "' + exec_str + '";\n  }\n}\n'
    return pmd.parse_config(text, PATH).commands[0]


class ExpandCommandTest(unittest.TestCase):
    def expand(self, exec_str):
        cmd = command(exec_str)
        exec_words.expand_command(cmd, VARIABLES, PATH)
        return cmd

    def refusal(self, exec_str):
        with self.assertRaises(Refused) as caught:
            self.expand(exec_str)
        self.assertEqual(caught.exception.line, 3)
        self.assertIn('cmd "g/x": ', caught.exception.message)
        return caught.exception.message

    def test_leading_assignments_become_env_taken_literally(self):
        cmd = self.expand("A=1 B=two ${BIN}/prog --url=$URL")
        self.assertEqual(cmd.env, {"A": "1", "B": "two"})
        self.assertEqual(cmd.argv, ["/opt/bin/prog", "--url=udpm://x?ttl=0"])

    def test_dollar_before_anything_else_is_kept(self):
        self.assertEqual(self.expand("prog $$ $1 a$").argv, ["prog", "$$", "$1", "a$"])

    def test_words_split_like_a_shell(self):
        self.assertEqual(self.expand("prog 'a b' cc").argv, ["prog", "a b", "cc"])

    def test_refusals(self):
        self.assertIn("undefined variable ${NOPE}", self.refusal("prog $NOPE/x"))
        self.assertIn("unterminated '${'", self.refusal("prog ${BIN"))
        self.assertIn("invalid variable name ${1X}", self.refusal("prog ${1X}"))
        self.assertIn("one-character word '5'", self.refusal("sleep 5"))
        self.assertIn("does not expand variables", self.refusal("A=$BIN prog"))
        self.assertIn("not NAME=VALUE", self.refusal("1A=b prog"))
        self.assertIn("no program after", self.refusal("A=b C=d"))
        self.assertIn("cannot split", self.refusal("prog 'aa"))


class DropsTrailingCharTest(unittest.TestCase):
    def test_procman_drops_a_last_one_character_word(self):
        for exec_str, dropped in (("sleep 5", True), ("s", True), ("sleep 50", False),
                                  ("sleep 5 ", False), ("prog --n=5", False)):
            with self.subTest(exec_str):
                self.assertEqual(exec_words.drops_trailing_char(exec_str), dropped)


if __name__ == "__main__":
    unittest.main()
