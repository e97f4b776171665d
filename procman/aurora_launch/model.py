"""What a .pmd file says, as plain data shared by the parser, the plan and the session."""

import os
from dataclasses import dataclass, field
from typing import Dict, List, Optional

DEFAULT_STOP_SIGNAL = 2
DEFAULT_STOP_TIME_ALLOWED = 7
RECORDER_PROGRAMS = {"lcm-logger"}


@dataclass
class CommandSpec:
    """One ``cmd`` block; ``argv``/``env`` are filled in by expand_commands."""
    name: str
    group: str
    line: int
    exec_str: str
    exec_line: int
    deputy: Optional[str]
    auto_respawn: bool
    stop_signal: int
    stop_time_allowed: int
    argv: List[str] = field(default_factory=list)
    env: Dict[str, str] = field(default_factory=dict)

    @property
    def full_name(self):
        return f"{self.group}/{self.name}" if self.group else self.name

    @property
    def log_name(self):
        return self.full_name.replace("/", ".") + ".log"

    @property
    def is_recorder(self):
        return bool(self.argv) and os.path.basename(self.argv[0]) in RECORDER_PROGRAMS


@dataclass
class Action:
    """One script action.  verb: start, stop, restart, wait_ms, wait_status,
    run_script; target_type: cmd, group, everything (or None)."""
    verb: str
    line: int
    target_type: Optional[str] = None
    target: Optional[str] = None
    wait_status: Optional[str] = None
    ms: int = 0

    def describe(self):
        if self.verb == "wait_ms":
            return f"wait ms {self.ms}"
        if self.verb == "run_script":
            return f'run_script "{self.target}"'
        if self.verb == "wait_status":
            return f'wait {self.target_type} "{self.target}" status "{self.wait_status}"'
        text = self.verb + " " + ("everything" if self.target_type == "everything"
                                  else f'{self.target_type} "{self.target}"')
        return text + (f' wait "{self.wait_status}"' if self.wait_status else "")


@dataclass
class Script:
    name: str
    line: int
    actions: List[Action]


@dataclass
class Config:
    path: str
    commands: List[CommandSpec]          # file order
    groups: Dict[str, int]               # full group path -> line first opened
    scripts: Dict[str, Script]

    def command(self, name):
        return next((c for c in self.commands if c.name == name), None)

    def commands_in_group(self, path):
        path = normalize_group_path(path)
        return [c for c in self.commands
                if c.group == path or c.group.startswith(path + "/")]

    def targets(self, action):
        """Commands an action applies to, in file order."""
        if action.target_type == "everything":
            return list(self.commands)
        if action.target_type == "cmd":
            return [self.command(action.target)]
        return self.commands_in_group(action.target)


def normalize_group_path(path):
    """procman's rule: surrounding slashes dropped, repeated slashes collapsed."""
    return "/".join(part for part in path.split("/") if part)
