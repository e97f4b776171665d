"""Exec strings into argv and env, as procman's deputy would run them; what it would run
differently (a dropped last word, unexpanded NAME=VALUE words) is refused instead."""

import os
import re
import shlex
import shutil

from .refused import Refused

NAME_RE = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


def drops_trailing_char(exec_str):
    """True when procman's exec parser would drop the last word: the string
    ends in a one-character word (e.g. ``sleep 5``)."""
    return (bool(exec_str) and not exec_str[-1].isspace()
            and (len(exec_str) == 1 or exec_str[-2].isspace()))


def expand_word(word, variables, fail):
    """Expand ``${NAME}`` and ``$NAME``; a ``$`` before anything else is kept."""
    out, pos = [], 0
    while pos < len(word):
        name, end = variable_at(word, pos, fail)
        if name is None:
            out.append(word[pos])
        elif name not in variables:
            fail(f"undefined variable ${{{name}}} in exec (set it in the environment "
                 f"or pass --var {name}=VALUE)")
        else:
            out.append(variables[name])
        pos = end
    return "".join(out)


def variable_at(word, pos, fail):
    """(name, end) of the variable reference at ``pos``, or (None, pos + 1)."""
    if word[pos] != "$":
        return None, pos + 1
    if word.startswith("{", pos + 1):
        end = word.find("}", pos + 2)
        if end < 0:
            fail(f"unterminated '${{' in {word!r}")
        name = word[pos + 2:end]
        if not NAME_RE.fullmatch(name):
            fail(f"invalid variable name ${{{name}}}")
        return name, end + 1
    match = NAME_RE.match(word, pos + 1)
    if not match:
        return None, pos + 1
    return match.group(0), match.end()


def expand_command(cmd, variables, path):
    """Fill cmd.argv and cmd.env from its exec string."""
    def fail(message):
        raise Refused(f'cmd "{cmd.full_name}": {message}', path, cmd.exec_line)

    if drops_trailing_char(cmd.exec_str):
        fail(f"exec ends in the one-character word '{cmd.exec_str[-1]}', which procman's exec "
             "parser silently drops; reorder the arguments or write it as a longer "
             "word (e.g. --opt=5)")
    try:
        words = shlex.split(cmd.exec_str)
    except ValueError as error:
        fail(f"cannot split exec into words: {error}")
    env = {}
    while words and "=" in words[0]:
        name, value = words.pop(0).split("=", 1)
        if not NAME_RE.fullmatch(name):
            fail(f"leading word '{name}={value}' is not NAME=VALUE with a valid variable name")
        if "$" in value:
            fail(f"procman does not expand variables in NAME=VALUE words ({name}={value})")
        env[name] = value
    if not words:
        fail("exec has no program after its NAME=VALUE words")
    cmd.env = env
    cmd.argv = [expand_word(word, variables, fail) for word in words]


def expand_commands(config, variables):
    for cmd in config.commands:
        expand_command(cmd, variables, config.path)


def resolve_program(argv0, env):
    """Path of the program that would run, or None when there is none."""
    if "/" in argv0:
        return argv0 if os.path.isfile(argv0) and os.access(argv0, os.X_OK) else None
    return shutil.which(argv0, path=env.get("PATH", os.defpath))
