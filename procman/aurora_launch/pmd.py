"""The .pmd parser: procman's sheriff syntax, refusing what the real sheriff would refuse
or run differently, so that a file checked here means the same thing to procman."""

import re
import signal
from dataclasses import dataclass
from pathlib import Path

from .model import (DEFAULT_STOP_SIGNAL, DEFAULT_STOP_TIME_ALLOWED, Action, CommandSpec,
                    Config, Script, normalize_group_path)
from .refused import Refused

ATTRIBUTE_TYPES = {  # key -> token kind its value must have
    "exec": "string",
    "deputy": "string",
    "auto_respawn": "string",
    "stop_signal": "int",
    "stop_time_allowed": "int",
}
IDENT_RE = re.compile(r"[A-Za-z_][A-Za-z0-9_-]*")
INT_RE = re.compile(r"[0-9]+")


@dataclass
class Token:
    kind: str       # ident, string, int, "{", "}", "=", ";", eof
    value: str
    line: int

    def describe(self):
        if self.kind == "eof":
            return "end of file"
        if self.kind == "string":
            return f'string "{self.value}"'
        if self.kind == "int":
            return f"integer {self.value}"
        return f"'{self.value}'"


def tokenize(text, path):
    """Split a .pmd file into tokens; comments are dropped."""
    tokens, pos, line = [], 0, 1
    while pos < len(text):
        char = text[pos]
        if char == "\n":
            line += 1
            pos += 1
        elif char.isspace():
            pos += 1
        elif char == "#":
            end = text.find("\n", pos)
            pos = len(text) if end < 0 else end
        elif char in "{}=;":
            tokens.append(Token(char, char, line))
            pos += 1
        elif char == '"':
            value, pos = read_string(text, pos, line, path)
            tokens.append(Token("string", value, line))
        elif match := IDENT_RE.match(text, pos):
            tokens.append(Token("ident", match.group(0), line))
            pos = match.end()
        elif match := INT_RE.match(text, pos):
            tokens.append(Token("int", match.group(0), line))
            pos = match.end()
        else:
            raise Refused(f"unexpected character {char!r}", path, line)
    tokens.append(Token("eof", "", line))
    return tokens


def read_string(text, pos, line, path):
    """Read the string literal whose opening quote is at ``pos``."""
    escapes = {"n": "\n", "r": "\r", "t": "\t"}
    chars = []
    pos += 1
    while pos < len(text) and text[pos] not in '"\n':
        if text[pos] == "\\" and pos + 1 < len(text) and text[pos + 1] != "\n":
            chars.append(escapes.get(text[pos + 1], text[pos + 1]))
            pos += 2
        else:
            chars.append(text[pos])
            pos += 1
    if pos >= len(text) or text[pos] != '"':
        raise Refused("unterminated string (a string must end on its line)", path, line)
    return "".join(chars), pos + 1


class Parser:
    """Recursive-descent parser for the supported .pmd subset."""

    def __init__(self, text, path):
        self.path = path
        self.tokens = tokenize(text, path)
        self.pos = 0
        self.commands = []
        self.groups = {}
        self.scripts = {}

    def parse(self):
        while self._peek().kind != "eof":
            token = self._next()
            if token.kind == "ident" and token.value == "cmd":
                self._parse_cmd("", token)
            elif token.kind == "ident" and token.value == "group":
                self._parse_group("")
            elif token.kind == "ident" and token.value == "script":
                self._parse_script()
            else:
                self._fail(token, f"expected 'cmd', 'group' or 'script', found {token.describe()}")
        return Config(self.path, self.commands, self.groups, self.scripts)

    # -- token helpers
    def _peek(self):
        return self.tokens[self.pos]

    def _next(self):
        token = self.tokens[self.pos]
        if token.kind != "eof":
            self.pos += 1
        return token

    def _fail(self, token, message):
        raise Refused(message, self.path, token.line)

    def _expect(self, kind, what):
        token = self._next()
        if token.kind != kind:
            self._fail(token, f"expected {what}, found {token.describe()}")
        return token

    def _expect_word(self, words, what=None):
        token = self._next()
        if token.kind != "ident" or token.value not in words:
            what = what or "one of " + ", ".join(f"'{w}'" for w in words)
            self._fail(token, f"expected {what}, found {token.describe()}")
        return token.value

    def _expect_status(self):
        token = self._next()
        if token.kind != "string" or token.value not in ("running", "stopped"):
            self._fail(token, f'expected "running" or "stopped", found {token.describe()}')
        return token.value

    def _expect_name(self, what):
        token = self._expect("string", f"a quoted {what} name")
        if not token.value.strip():
            self._fail(token, f"empty {what} name")
        if "/" in token.value and what != "script":
            self._fail(token, f"'/' is not allowed in a {what} name (\"{token.value}\")")
        return token

    # -- cmd
    def _parse_cmd(self, group, cmd_token):
        name_token = self._expect_name("cmd")
        name = name_token.value
        previous = next((c for c in self.commands if c.name == name), None)
        if previous:
            self._fail(name_token, f'duplicate cmd "{name}" (first defined on line '
                                   f"{previous.line}; procman needs command names unique "
                                   "across groups)")
        self._expect("{", "'{'")
        attributes = {}
        while self._peek().kind == "ident":
            key_token = self._next()
            attributes[key_token.value] = self._parse_attribute(name, key_token, attributes)
        self._expect("}", "an attribute or '}'")
        self.commands.append(self._make_command(name, group, cmd_token, attributes))

    def _parse_attribute(self, cmd_name, key_token, attributes):
        key = key_token.value
        if key not in ATTRIBUTE_TYPES:
            self._fail(key_token, f'cmd "{cmd_name}": unknown attribute \'{key}\' '
                                  f"(allowed: {', '.join(ATTRIBUTE_TYPES)})")
        if key in attributes:
            self._fail(key_token, f'cmd "{cmd_name}": duplicate attribute \'{key}\' '
                                  f"(first set on line {attributes[key][1]})")
        self._expect("=", f"'=' after '{key}'")
        value_token = self._next()
        wanted = ATTRIBUTE_TYPES[key]
        if value_token.kind != wanted:
            if wanted == "int":
                self._fail(value_token, f'cmd "{cmd_name}": {key} must be an unquoted integer, '
                                        f"e.g. {key} = 2; (procman's grammar refuses "
                                        f"{value_token.describe()})")
            self._fail(value_token, f'cmd "{cmd_name}": {key} must be a quoted string, '
                                    f"found {value_token.describe()}")
        self._expect(";", f"';' after the value of '{key}'")
        value = int(value_token.value) if wanted == "int" else value_token.value
        return value, value_token.line

    def _make_command(self, name, group, cmd_token, attributes):
        def fail(key, message):
            line = attributes[key][1] if key in attributes else cmd_token.line
            raise Refused(f'cmd "{name}": {message}', self.path, line)

        if "exec" not in attributes or not attributes["exec"][0].strip():
            fail("exec", "missing required attribute 'exec'")
        auto_respawn = attributes.get("auto_respawn", ("false", 0))[0]
        if auto_respawn not in ("true", "false"):
            fail("auto_respawn", f'auto_respawn must be "true" or "false", not "{auto_respawn}"')
        stop_signal = attributes.get("stop_signal", (DEFAULT_STOP_SIGNAL, 0))[0]
        if stop_signal not in {int(s) for s in signal.valid_signals()} or stop_signal == 0:
            fail("stop_signal", f"stop_signal {stop_signal} is not a signal number")
        stop_time = attributes.get("stop_time_allowed", (DEFAULT_STOP_TIME_ALLOWED, 0))[0]
        if stop_time < 1:
            fail("stop_time_allowed", "stop_time_allowed must be at least 1 (seconds)")
        return CommandSpec(
            name=name, group=group, line=cmd_token.line,
            exec_str=attributes["exec"][0], exec_line=attributes["exec"][1],
            deputy=attributes.get("deputy", (None, 0))[0],
            auto_respawn=auto_respawn == "true",
            stop_signal=stop_signal, stop_time_allowed=stop_time)

    # -- group
    def _parse_group(self, parent):
        name_token = self._expect_name("group")
        path = f"{parent}/{name_token.value}" if parent else name_token.value
        self.groups.setdefault(path, name_token.line)
        self._expect("{", "'{'")
        while self._peek().kind == "ident" and self._peek().value in ("cmd", "group"):
            token = self._next()
            if token.value == "cmd":
                self._parse_cmd(path, token)
            else:
                self._parse_group(path)
        token = self._next()
        if token.kind != "}":
            self._fail(token, f'expected \'cmd\', \'group\' or \'}}\' in group "{path}", '
                              f"found {token.describe()}")

    # -- script
    def _parse_script(self):
        name_token = self._expect_name("script")
        name = name_token.value
        if name in self.scripts:
            self._fail(name_token, f'duplicate script "{name}" '
                                   f"(first defined on line {self.scripts[name].line})")
        self._expect("{", "'{'")
        actions = []
        while self._peek().kind == "ident":
            actions.append(self._parse_action(name))
        token = self._next()
        if token.kind != "}":
            self._fail(token, f'expected a script action or \'}}\' in script "{name}", '
                              f"found {token.describe()}")
        self.scripts[name] = Script(name, name_token.line, actions)

    def _parse_action(self, script_name):
        verb_token = self._next()
        verb = verb_token.value
        if verb in ("start", "stop", "restart"):
            action = self._parse_start_stop(verb, verb_token.line)
        elif verb == "wait":
            action = self._parse_wait(verb_token.line)
        elif verb == "run_script":
            target = self._expect("string", "a quoted script name").value
            action = Action("run_script", verb_token.line, target=target)
        else:
            self._fail(verb_token, f'script "{script_name}": unknown action \'{verb}\' '
                                   "(expected start, stop, restart, wait or run_script)")
        self._expect(";", "';' at the end of the action")
        return action

    def _parse_start_stop(self, verb, line):
        target_type = self._expect_word(("cmd", "group", "everything"))
        target = None
        if target_type != "everything":
            target = self._expect("string", f"a quoted {target_type} name").value
        wait_status = None
        if self._peek().kind == "ident":
            self._expect_word(("wait",), "'wait' or ';'")
            wait_status = self._expect_status()
        return Action(verb, line, target_type, target, wait_status)

    def _parse_wait(self, line):
        kind = self._expect_word(("ms", "cmd", "group"))
        if kind == "ms":
            ms = self._expect("int", "a number of milliseconds").value
            return Action("wait_ms", line, ms=int(ms))
        target = self._expect("string", f"a quoted {kind} name").value
        self._expect_word(("status",))
        return Action("wait_status", line, kind, target, self._expect_status())


# -- references between the parts of a file

def validate_config(config):
    """Refuse unknown names in scripts, run_script cycles, clashing log names."""
    for script in config.scripts.values():
        for action in script.actions:
            check_action_target(config, script, action)
    for script in config.scripts.values():
        check_no_cycle(config, script, [])
    seen = {}
    for cmd in config.commands:
        if cmd.log_name in seen:
            raise Refused(f'cmd "{cmd.full_name}" and cmd "{seen[cmd.log_name].full_name}" '
                          f"would share the log file {cmd.log_name}", config.path, cmd.line)
        seen[cmd.log_name] = cmd


def check_action_target(config, script, action):
    def fail(message):
        raise Refused(f'script "{script.name}": {message}', config.path, action.line)

    if action.verb == "run_script" and action.target not in config.scripts:
        fail(f'unknown script "{action.target}" (scripts: {", ".join(config.scripts)})')
    if action.target_type == "cmd" and config.command(action.target) is None:
        known = ", ".join(c.name for c in config.commands) or "none"
        hint = " (scripts name commands by their cmd name, without the group)" \
            if "/" in action.target else ""
        fail(f'unknown cmd "{action.target}"{hint} (commands: {known})')
    if action.target_type == "group" and not normalize_group_path(action.target):
        fail(f'empty group name "{action.target}"')
    if action.target_type == "group" and not config.commands_in_group(action.target):
        known = ", ".join(g for g in config.groups if config.commands_in_group(g)) or "none"
        fail(f'unknown group "{action.target}", or a group without commands (groups: {known})')


def check_no_cycle(config, script, path):
    if script.name in path:
        chain = " -> ".join(path + [script.name])
        raise Refused(f'script "{script.name}" calls itself through run_script ({chain})',
                      config.path, script.line)
    for action in script.actions:
        if action.verb == "run_script":
            check_no_cycle(config, config.scripts[action.target], path + [script.name])


def load_config(path):
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as error:
        raise Refused(f"cannot read {path}: {error}")
    return parse_config(text, path)


def parse_config(text, path):
    """The Config a .pmd text describes; ``path`` only names it in refusals."""
    config = Parser(text, path).parse()
    validate_config(config)
    return config
