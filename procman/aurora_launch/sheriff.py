"""The sheriff role (``aurora-launch FILE.pmd --sheriff``): the .pmd's script as in a single-host
session, but every command is run by the deputy its ``deputy`` names, ordered over LCM the way
procman's sheriff orders its deputies: the whole wish for each deputy on PM_ORDERS at 1 Hz and
on every change (a new desired_runid starts a command, force_quit stops it), orders only to a
deputy once it has reported, each command's state from the deputies' PM_INFO reports.

Bounded waits: a deputy that has commands to start and has not reported for --deputy-timeout
seconds is named (a problem: exit status 1); its commands waiting to start are given up (failed),
stops it does not confirm are recorded as unconfirmed, so no script wait and no stop waits on it
for ever.  A deputy that never reported at all ends the session.

The deputies' PM_OUTPUT (what their commands printed, and their own notes) is written into
this run folder, deputies/<deputy>/<command log name> and deputies/<deputy>/deputy-notes.txt,
from this sheriff's start on: output printed before it started is only in the deputy's log."""

import os
import re
import socket
import time

from . import bus
from .command_run import (FAILED, IDLE, RESPAWN_WAIT, RUNNING, STARTING, STOPPED, STOPPING,
                          exit_words)
from .run_folder import utc_text
from .session import Session

ORDERS_PERIOD_S = 1.0
OUTPUT_FOLDER = "deputies"
NOTES_NAME = "deputy-notes.txt"   # not *.log: no command's log name can be it
OUTPUT_QUIET_S = 0.3              # at the stop: the deputies' last output, until this quiet
OUTPUT_DRAIN_S = 2.0              # ... but no longer than this
UNSAFE_NAME_RE = re.compile(r"[^A-Za-z0-9._-]")


def folder_name(deputy_id):
    """A deputy's name as one path component (procman allows any string)."""
    name = UNSAFE_NAME_RE.sub("_", deputy_id) or "_"
    return "_" + name if name in (".", "..") else name


def returncode_of(status):
    """A waitpid status (cmd_status_t.exit_code) as Popen's returncode."""
    if os.WIFSIGNALED(status):
        return -os.WTERMSIG(status)
    if os.WIFEXITED(status):
        return os.WEXITSTATUS(status)
    return status


class RemoteDeputy:
    """What the sheriff knows of one deputy."""

    def __init__(self, deputy_id):
        self.deputy_id = deputy_id
        self.heard_at = None          # monotonic time of its last PM_INFO
        self.info_utime = 0
        self.reports = 0
        self.status = {}              # command_id -> cmd_status_t
        self.first_needed_at = None   # monotonic time a command of it was first ordered to start
        self.missing = False
        self.next_orders_at = 0.0
        self.folder = os.path.join(OUTPUT_FOLDER, folder_name(deputy_id))
        self.notes = {"file": os.path.join(self.folder, NOTES_NAME), "bytes": 0, "messages": 0}


class SheriffSession(Session):
    def __init__(self, config, script_name, run_dir, run_id, base_env, meta, args, url):
        super().__init__(config, script_name, run_dir, run_id, base_env, meta, args)
        self.url = url
        self.deputy_timeout_s = args.deputy_timeout
        self.types = bus.load_types()
        self.bus = None
        self.sheriff_id = f"{socket.gethostname()}:{os.getpid()}"
        self.deputies = {}
        for run in self.runs.values():
            run.desired_runid = 0
            run.force_quit = False
            run.remote_pid = 0
            run.reported_runid = 0
            deputy = self.deputies.setdefault(run.spec.deputy, RemoteDeputy(run.spec.deputy))
            run.output = {"deputy": run.spec.deputy, "bytes": 0, "messages": 0,
                          "file": os.path.join(deputy.folder, run.spec.log_name)}
        # (deputy, command_id as in the orders) -> run: where a PM_OUTPUT text goes
        self.by_command_id = {(r.spec.deputy, r.spec.name): r for r in self.runs.values()}
        self.deputy_events = []
        self.counters = {"orders_sent": 0, "info_received": 0, "info_for_unknown": 0,
                         "output_received": 0, "output_for_unknown": 0,
                         "output_for_unknown_command": 0}
        self.last_output_at = 0.0
        self.write_errors = set()

    def runs_of(self, deputy_id):
        return [r for r in self.runs.values() if r.spec.deputy == deputy_id]

    # -- entry point
    def run(self):
        self.bus = bus.Bus(self.url)
        self.bus.subscribe(bus.INFO, self.on_info)
        self.bus.subscribe(bus.OUTPUT, self.on_output)
        msg = self.types.discovery_t()
        msg.utime, msg.transmitter_id, msg.nonce = bus.now_utime(), self.sheriff_id, os.getpid()
        self.bus.publish(bus.DISCOVER, msg.encode())
        self.info(f"sheriff {self.sheriff_id} on {self.url}; deputies "
                  + ", ".join(f'"{d}" ({len(self.runs_of(d))} commands)' for d in self.deputies))
        try:
            return super().run()
        finally:
            self.bus.close()

    def print_start_note(self):
        print("note: sheriff: every command runs on the deputy its \"deputy\" names")

    def stop_session(self):
        """Commands a deputy is starting or about to respawn get their force_quit too."""
        self.stopping = True
        for run in self.runs.values():
            if run.state in (STARTING, RESPAWN_WAIT):
                self.begin_stop(run, "session")
        super().stop_session()
        if not self.escalated and any(d.heard_at is not None for d in self.deputies.values()):
            # The deputies send a command's last output before the report of its stop; what
            # is still on its way (a long output is sent at 10 Hz) gets a short, bounded wait.
            self.wait(lambda: time.monotonic() - self.last_output_at >= OUTPUT_QUIET_S,
                      timeout=OUTPUT_DRAIN_S, during_stop=True)

    # -- the loop
    def poll(self):
        now = time.monotonic()
        self.check_duration_and_escalation(now)
        self.bus.handle_pending()
        for deputy in self.deputies.values():
            self.check_deputy(deputy, now)
            if deputy.heard_at is not None and now >= deputy.next_orders_at:
                self.send_orders(deputy)
        for run in self.runs.values():
            self.follow(run, now)

    def check_deputy(self, deputy, now):
        if deputy.first_needed_at is None:
            return
        since = deputy.heard_at if deputy.heard_at is not None else deputy.first_needed_at
        silent_s = now - since
        if silent_s < self.deputy_timeout_s or deputy.missing:
            return
        deputy.missing = True
        names = ", ".join(r.name for r in self.runs_of(deputy.deputy_id))
        if deputy.heard_at is None:
            text = (f'deputy "{deputy.deputy_id}" has not reported on {bus.INFO} within '
                    f"{self.deputy_timeout_s:g} s (its commands: {names}); is "
                    f'"aurora-launch --deputy {deputy.deputy_id}" (or procman-deputy -i '
                    f"{deputy.deputy_id}) running on {self.url}?")
            self.stop_requested = self.stop_requested or f'deputy "{deputy.deputy_id}" absent'
        else:
            text = (f'deputy "{deputy.deputy_id}" silent for {silent_s:.1f} s '
                    f"(last report {deputy.reports}; its commands: {names})")
        self.deputy_events.append({"utc": utc_text(), "deputy": deputy.deputy_id,
                                   "event": "missing", "silent_s": round(silent_s, 1)})
        self.problem(text)
        for run in self.runs_of(deputy.deputy_id):
            if run.state == STARTING:
                run.state = FAILED
                run.lives.append({"start_utc": utc_text(), "pid": None,
                                  "error": f'deputy "{deputy.deputy_id}" not reporting'})
            elif run.state == STOPPING:
                self.finish_stop(run, "unconfirmed: deputy not reporting")
        self.write_manifest()

    def send_orders(self, deputy):
        orders = self.types.orders_t()
        orders.utime, orders.deputy_id = bus.now_utime(), deputy.deputy_id
        orders.sheriff_id = self.sheriff_id
        for run in self.runs_of(deputy.deputy_id):
            desired = self.types.cmd_desired_t()
            desired.cmd = bus.command_of(self.types, run.spec)
            desired.desired_runid, desired.force_quit = run.desired_runid, run.force_quit
            orders.cmds.append(desired)
        orders.ncmds = len(orders.cmds)
        self.bus.publish(bus.ORDERS, orders.encode())
        self.counters["orders_sent"] += 1
        deputy.next_orders_at = time.monotonic() + ORDERS_PERIOD_S

    def on_info(self, data):
        msg = bus.decode(self.types.deputy_info_t, data, self.counters)
        if msg is None:
            return
        deputy = self.deputies.get(msg.deputy_id)
        if deputy is None:
            self.counters["info_for_unknown"] += 1
            return
        if msg.utime < deputy.info_utime:
            return
        first = deputy.heard_at is None
        deputy.info_utime, deputy.heard_at = msg.utime, time.monotonic()
        deputy.reports += 1
        self.counters["info_received"] += 1
        deputy.status = {s.cmd.command_id: s for s in msg.cmds}
        if first:
            self.first_report(deputy)
        elif deputy.missing:
            deputy.missing = False
            self.deputy_events.append({"utc": utc_text(), "deputy": deputy.deputy_id,
                                       "event": "reporting again"})
            self.info(f'deputy "{deputy.deputy_id}" reports again')

    def on_output(self, data):
        """procman's PM_OUTPUT: each command's text appended to its copy, the deputy's own
        notes (command_id "") to its notes file and to stdout."""
        msg = bus.decode(self.types.output_t, data, self.counters)
        if msg is None:
            return
        deputy = self.deputies.get(msg.deputy_id)
        if deputy is None:
            self.counters["output_for_unknown"] += 1
            return
        self.counters["output_received"] += 1
        self.last_output_at = time.monotonic()
        for command_id, text in zip(msg.command_ids, msg.text):
            if command_id == "":
                record = deputy.notes
                for line in text.splitlines():
                    self.info(f'deputy "{deputy.deputy_id}" says: {line}')
            else:
                run = self.by_command_id.get((deputy.deputy_id, command_id))
                if run is None:
                    self.counters["output_for_unknown_command"] += 1
                    continue
                record = run.output
            self.append_output(record, text)

    def append_output(self, record, text):
        path = os.path.join(self.run_dir, record["file"])
        data = text.encode("utf-8")
        try:
            os.makedirs(os.path.dirname(path), exist_ok=True)
            with open(path, "ab") as stream:
                stream.write(data)
        except OSError as error:
            if path not in self.write_errors:   # once per file; the session goes on
                self.write_errors.add(path)
                self.problem(f"cannot write the deputies' output to {path}: "
                             f"{error.strerror or error}")
            return
        record["bytes"] += len(data)
        record["messages"] += 1

    def first_report(self, deputy):
        """Run ids go on from what the deputy already ran (an earlier sheriff's session)."""
        self.info(f'deputy "{deputy.deputy_id}" reports ({len(deputy.status)} commands known)')
        self.deputy_events.append({"utc": utc_text(), "deputy": deputy.deputy_id,
                                   "event": "first report"})
        for run in self.runs_of(deputy.deputy_id):
            old = deputy.status.get(run.spec.name)
            if old is None:
                continue
            if old.pid > 0 and old.actual_runid != 0 and run.state in (IDLE, STARTING):
                # Running on an earlier sheriff's orders: taken over, not restarted (procman).
                run.desired_runid = old.actual_runid
                run.state = STARTING
                self.info(f'{run.name} already runs on deputy "{deputy.deputy_id}" (pid '
                          f"{old.pid}): taken over")
            elif old.actual_runid >= run.desired_runid:
                run.desired_runid = old.actual_runid + (1 if run.state == STARTING else 0)
        deputy.next_orders_at = 0.0

    # -- each command's state, from its deputy's reports
    def follow(self, run, now):
        deputy = self.deputies[run.spec.deputy]
        status = deputy.status.get(run.spec.name)
        if status is None or deputy.missing or run.state not in (STARTING, RUNNING, RESPAWN_WAIT,
                                                                 STOPPING):
            if run.state == STOPPING and now >= run.stop_deadline and not deputy.missing:
                self.problem(f'cmd "{run.name}": deputy "{run.spec.deputy}" did not report it '
                             f"stopped within {run.stop_deadline - run.stop_begun:.0f} s")
                self.finish_stop(run, "unconfirmed")
            return
        current = status.actual_runid == run.desired_runid
        if run.state == STOPPING:
            if status.pid == 0:
                run.reported_status = status.exit_code
                self.finish_stop(run, "exited")
            elif now >= run.stop_deadline:
                self.problem(f'cmd "{run.name}": deputy "{run.spec.deputy}" still reports pid '
                             f"{status.pid} {run.stop_deadline - run.stop_begun:.0f} s after "
                             "the stop order")
                self.finish_stop(run, "unconfirmed")
            return
        if not current:
            return
        if status.pid > 0 and status.pid != run.remote_pid:
            self.record_remote_start(run, status.pid)
        elif status.pid == 0 and run.state in (STARTING, RUNNING):
            self.record_remote_exit(run, status.exit_code)

    def record_remote_start(self, run, pid):
        if run.remote_pid:
            self.close_life(run, None)
        run.remote_pid = pid
        run.start_count += 1
        run.state = RUNNING
        run.lives.append({"start_utc": utc_text(), "pid": pid, "deputy": run.spec.deputy})
        if run not in self.start_order:
            self.start_order.append(run)
        self.info(f'start {run.name} on deputy "{run.spec.deputy}" pid {pid} (#{run.start_count})')
        self.write_manifest()

    def close_life(self, run, status):
        life = run.lives[-1] if run.lives else None
        if life is not None and "exit_utc" not in life:
            life["exit_utc"] = utc_text()
            if status is not None:
                code = returncode_of(status)
                life.update({"exit_code": code if code >= 0 else None,
                             "exit_signal": -code if code < 0 else None})

    def record_remote_exit(self, run, status):
        code = returncode_of(status)
        self.close_life(run, status)
        run.remote_pid = 0
        words = exit_words(code)
        if run.spec.auto_respawn:
            run.state = RESPAWN_WAIT
            self.info(f'exit {run.name} on deputy "{run.spec.deputy}" {words}; the deputy '
                      "respawns it")
        else:
            run.state = STOPPED
            self.info(f'exit {run.name} on deputy "{run.spec.deputy}" {words}; stays stopped')
            if code != 0:
                self.problem(f'cmd "{run.name}" on deputy "{run.spec.deputy}" exited with '
                             f"{words} and has no auto_respawn")
        self.write_manifest()

    # -- orders: what the single-host session does to a process, sent to the deputy
    def start(self, run):
        deputy = self.deputies[run.spec.deputy]
        if deputy.missing and deputy.heard_at is None:
            run.state = FAILED
            return False
        run.desired_runid += 1
        run.force_quit = False
        run.state = STARTING
        if deputy.first_needed_at is None:
            deputy.first_needed_at = time.monotonic()
        deputy.next_orders_at = 0.0
        self.info(f'order start {run.name} to deputy "{run.spec.deputy}"')
        return True

    def begin_stop(self, run, reason):
        spec = run.spec
        now = time.monotonic()
        run.state = STOPPING
        run.force_quit = True
        run.stop_begun = now
        # The deputy's own bound (stop_time_allowed, then SIGKILL) plus two reports' time.
        run.stop_deadline = now + spec.stop_time_allowed + 2 * ORDERS_PERIOD_S + 3.0
        run.stop_record = {"cmd": run.name, "reason": reason, "utc": utc_text(),
                           "signal": spec.stop_signal, "deputy": spec.deputy, "result": None}
        self.stop_order.append(run.stop_record)
        self.deputies[spec.deputy].next_orders_at = 0.0
        self.info(f'order stop {run.name} to deputy "{spec.deputy}"')

    def order_stop(self, run, reason="script"):
        run.restart_after_stop = False
        if run.state == STARTING:
            self.begin_stop(run, reason)
        else:
            super().order_stop(run, reason)
            if run.state == STOPPED:
                run.force_quit = True
                self.deputies[run.spec.deputy].next_orders_at = 0.0

    def finish_stop(self, run, result):
        self.close_life(run, getattr(run, "reported_status", None))
        run.remote_pid = 0
        self.mark_stopped(run, result, f"stopped {run.name} on deputy \"{run.spec.deputy}\" ({result})")

    def kill_everything(self):
        """A second SIGINT: the deputies enforce stop_time_allowed; stop waiting for them."""
        self.escalated = True
        self.problem("second stop signal: not waiting for the deputies' stop reports")
        for run in self.runs.values():
            if run.state in (STARTING, RUNNING, RESPAWN_WAIT):
                self.begin_stop(run, "escalation")
        for deputy in self.deputies.values():
            if deputy.heard_at is not None:
                self.send_orders(deputy)
        for run in self.runs.values():
            if run.state == STOPPING:
                self.finish_stop(run, "unconfirmed (escalation)")

    # -- manifest
    def write_manifest(self):
        self.meta.update({
            "role": "sheriff", "sheriff_id": self.sheriff_id, "lcm_url": self.url,
            "deputy_events": self.deputy_events, "counters": self.counters,
            "deputy_reports": {d.deputy_id: d.reports for d in self.deputies.values()},
            "remote_output": {
                "what": "PM_OUTPUT as received from this sheriff's start on (output printed "
                        "before it is only in the deputy's own log); files relative to this "
                        "run folder",
                "commands": {r.name: r.output for r in self.runs.values()},
                "deputy_notes": {d.deputy_id: d.notes for d in self.deputies.values()}}})
        super().write_manifest()
