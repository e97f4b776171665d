"""The run folder: its name, its creation and the records copied into it, so that one
session's folder says what ran (file, config, commit) without the tree it came from."""

import datetime
import json
import os
import re
import shutil
import subprocess
from pathlib import Path

from .refused import Refused

TAG_RE = re.compile(r"[A-Za-z0-9._-]+")


def utc_now():
    return datetime.datetime.now(datetime.timezone.utc)


def utc_text(moment=None):
    return (moment or utc_now()).strftime("%Y-%m-%dT%H:%M:%S.%f")[:-3] + "Z"


def choose_run_dir(args, pmd_path):
    """(absolute run folder, run id) from the command line."""
    if args.run_dir:
        if args.logs_root or args.tag:
            raise Refused("--run-dir cannot be combined with --logs-root or --tag")
        run_dir = os.path.abspath(args.run_dir)
        return run_dir, os.path.basename(run_dir.rstrip("/"))
    tag = args.tag or Path(pmd_path).stem
    if not TAG_RE.fullmatch(tag):
        raise Refused(f"tag {tag!r} may only hold letters, digits, '.', '_' and '-'")
    run_id = utc_now().strftime("%Y%m%dT%H%M%SZ") + "-" + tag
    return os.path.abspath(os.path.join(args.logs_root or "logs", run_id)), run_id


def create_run_dir(run_dir):
    if os.path.lexists(run_dir):
        raise Refused(f"run folder {run_dir} already exists")
    os.makedirs(os.path.dirname(run_dir), exist_ok=True)
    try:
        os.mkdir(run_dir)
    except FileExistsError:
        raise Refused(f"run folder {run_dir} already exists")


def git_info(directory):
    """{"commit", "dirty"} of the repository holding ``directory``, or None."""
    def git(*args):
        return subprocess.run(["git", "-C", directory, *args], capture_output=True,
                              text=True, timeout=20)
    try:
        if git("rev-parse", "--is-inside-work-tree").returncode != 0:
            return None
        head = git("rev-parse", "HEAD")
        status = git("status", "--porcelain")
    except (OSError, subprocess.TimeoutExpired):
        return None
    return {
        "commit": head.stdout.strip() if head.returncode == 0 else None,
        "dirty": bool(status.stdout.strip()) if status.returncode == 0 else None,
        "repository": directory,
    }


def copy_config_dir(source, run_dir):
    """Copy the folder into RUN_DIR/config; return the manifest entry."""
    if not source or not os.path.isdir(source):
        return None
    target = os.path.join(run_dir, "config")
    shutil.copytree(source, target, symlinks=False)
    files = sorted(str(p.relative_to(target)) for p in Path(target).rglob("*") if p.is_file())
    return {"source": os.path.abspath(source), "copy": "config", "files": files}


def write_json_atomically(path, data):
    temporary = path + ".tmp"
    with open(temporary, "w", encoding="utf-8") as stream:
        json.dump(data, stream, indent=2)
        stream.write("\n")
    os.replace(temporary, path)
