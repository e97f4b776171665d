"""The command line: flags in, refusals printed as ``FILE:LINE: message`` or
``aurora-launch: error: ...``, and the exit code (0 clean, 1 failed, 2 refused)."""

import argparse
import os
import shutil
import socket
import sys

from .exec_words import NAME_RE, expand_commands, resolve_program
from .plan import planned_start_order, print_plan, session_actions
from .pmd import load_config
from .refused import EXIT_FAILURE, EXIT_OK, EXIT_REFUSED, Refused
from .run_folder import choose_run_dir, copy_config_dir, create_run_dir, git_info
from .session import Session

LAUNCHER_VARIABLES = ("AURORA_RUN_DIR", "AURORA_RUN_ID")


def parse_args(argv):
    parser = argparse.ArgumentParser(
        prog="aurora-launch",
        description="Run a procman sheriff config (.pmd) on this host.")
    parser.add_argument("pmd", metavar="FILE.pmd")
    parser.add_argument("--script", help="run this script instead of 'start everything'")
    parser.add_argument("--logs-root", help="parent of the run folder (default: ./logs)")
    parser.add_argument("--tag", help="run id suffix (default: the .pmd file's stem)")
    parser.add_argument("--run-dir", help="use exactly this run folder")
    parser.add_argument("--duration", type=float, metavar="SECONDS",
                        help="stop the session after this many seconds")
    parser.add_argument("--var", action="append", default=[], metavar="NAME=VALUE",
                        help="define or override a variable (repeatable)")
    parser.add_argument("--check", action="store_true",
                        help="validate and print the plan; start nothing")
    parser.add_argument("--quiet", action="store_true", help="print errors only")
    args = parser.parse_args(argv)
    if args.duration is not None and args.duration <= 0:
        parser.error("--duration must be positive")
    return args


def parse_vars(pairs):
    variables = {}
    for pair in pairs:
        name, sep, value = pair.partition("=")
        if not sep or not NAME_RE.fullmatch(name):
            raise Refused(f"--var {pair!r}: expected NAME=VALUE")
        if name in LAUNCHER_VARIABLES:
            raise Refused(f"--var {name}: this variable is set by aurora-launch itself")
        variables[name] = value
    return variables


def missing_programs(order, base_env):
    """Why each command of ``order`` could not start: its program is not there."""
    missing = []
    for cmd in order:
        if resolve_program(cmd.argv[0], dict(base_env, **cmd.env)) is None:
            missing.append(f'cmd "{cmd.full_name}": program {cmd.argv[0]!r} not found '
                           "or not executable")
    return missing


def main(argv):
    args = parse_args(argv)
    try:
        config = load_config(args.pmd)
        check_script_exists(config, args)
        run_dir, run_id = choose_run_dir(args, args.pmd)
        session_env = dict(parse_vars(args.var), AURORA_RUN_DIR=run_dir, AURORA_RUN_ID=run_id)
        base_env = dict(os.environ, **session_env)
        expand_commands(config, base_env)
        if args.check:
            print_plan(config, args.script, run_dir, session_env, base_env)
            return EXIT_OK
        if not programs_found(config, args.script, base_env):
            return EXIT_FAILURE
        create_run_dir(run_dir)
    except Refused as error:
        print_refusal(error)
        return EXIT_REFUSED
    return run_session(args, config, run_dir, run_id, base_env, session_env)


def check_script_exists(config, args):
    if args.script is not None and args.script not in config.scripts:
        raise Refused(f'{args.pmd}: no script "{args.script}" '
                      f"(scripts: {', '.join(config.scripts) or 'none'})")


def programs_found(config, script_name, base_env):
    """Checked for every planned start before anything starts: a session that would
    fail half-way is not begun.  Prints each missing program; True when none is."""
    order = planned_start_order(config, session_actions(config, script_name))
    missing = missing_programs(order, base_env)
    for text in missing:
        print(f"aurora-launch: error: {text} (nothing was started)", file=sys.stderr)
    return not missing


def print_refusal(error):
    """A refusal with a file line names it; one without says who refuses."""
    prefix = "" if error.line is not None else "aurora-launch: error: "
    print(prefix + str(error), file=sys.stderr)


def run_session(args, config, run_dir, run_id, base_env, session_env):
    try:
        meta = session_meta(args, config, run_dir, base_env, session_env)
    except OSError as error:
        print(f"aurora-launch: error: cannot fill the run folder {run_dir}: {error}",
              file=sys.stderr)
        return EXIT_FAILURE
    return Session(config, args.script, run_dir, run_id, base_env, meta, args).run()


def session_meta(args, config, run_dir, base_env, session_env):
    """Copy session.pmd and the config folder; the manifest's fixed part."""
    shutil.copyfile(args.pmd, os.path.join(run_dir, "session.pmd"))
    return {
        "pmd_file": os.path.abspath(args.pmd),
        "pmd_copy": "session.pmd",
        "host": socket.gethostname(),
        "git": git_info(os.path.dirname(os.path.abspath(args.pmd))),
        "launcher_argv": list(sys.argv),
        "session_env": session_env,
        "deputies": sorted({c.deputy for c in config.commands if c.deputy}),
        "config_dir": copy_config_dir(base_env.get("AURORA_CONFIG_DIR"), run_dir),
    }
