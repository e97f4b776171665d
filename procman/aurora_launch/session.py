"""A session on this host with procman's semantics: the script's actions, respawn with
back-off, stops in reverse start order with the recorder last, and the manifest that
records all of it as it happens (a crash of the launcher still leaves a true record)."""

import os
import shlex
import signal
import subprocess
import sys
import time

from .command_run import (FAILED, IDLE, RESPAWN_WAIT, RUNNING, STOPPED, STOPPING, CommandRun,
                          exit_words, group_alive, signal_name)
from .plan import print_deputy_note, session_actions
from .refused import EXIT_FAILURE, EXIT_OK
from .run_folder import utc_text, write_json_atomically

RECORDER_GRACE_S = 1.0   # lcm-logger drops its unwritten queue on SIGINT
RESPAWN_FIRST_DELAY_S = 0.5
RESPAWN_MAX_DELAY_S = 8.0
RESPAWN_RESET_UPTIME_S = 10.0
KILL_REAP_TIMEOUT_S = 5.0
TICK_S = 0.02


class Session:
    """Runs one session: the script's actions, supervision, the stop."""

    def __init__(self, config, script_name, run_dir, run_id, base_env, meta, args):
        self.config = config
        self.script_name = script_name
        self.run_dir = run_dir
        self.run_id = run_id
        self.meta = meta
        self.quiet = args.quiet
        self.duration = args.duration
        self.runs = {c.full_name: CommandRun(c, run_dir, base_env) for c in config.commands}
        self.start_order = []         # CommandRun, first start first
        self.stop_order = []          # records of every stop actually ordered
        self.problems = []
        self.stop_requested = None    # reason text once a session stop is due
        self.stopping = False
        self.escalate = False
        self.escalated = False
        self.started_utc = utc_text()
        self.stopped_utc = None
        self.t0 = time.monotonic()

    # -- reporting
    def info(self, text):
        if not self.quiet:
            print(f"[{utc_text()[11:]}] {text}", flush=True)

    def error(self, text):
        print(f"aurora-launch: error: {text}", file=sys.stderr, flush=True)

    def problem(self, text):
        self.problems.append(text)
        self.error(text)

    # -- entry point
    def install_signal_handlers(self):
        return {s: signal.signal(s, self._on_signal) for s in (signal.SIGINT, signal.SIGTERM)}

    @staticmethod
    def restore_signal_handlers(previous):
        for signum, handler in previous.items():
            signal.signal(signum, handler)

    def run(self):
        previous = self.install_signal_handlers()
        try:
            self.write_manifest()
            if not self.quiet:
                self.print_start_note()
            self.info(f"session {self.run_id} in {self.run_dir}")
            self.run_actions(session_actions(self.config, self.script_name))
            if not self.stop_requested:
                self.wait(lambda: not any(r.active for r in self.runs.values()))
            if not self.stop_requested:
                self.info("no command is running any more")
                self.stop_requested = "nothing left running"
        finally:
            self.stop_session()
            self.stopped_utc = utc_text()
            self.write_manifest()
            self.restore_signal_handlers(previous)
        return self.report_result()

    def print_start_note(self):
        print_deputy_note(self.config)

    def report_result(self):
        if self.problems:
            self.error(f"session {self.run_id} ended with {len(self.problems)} problem(s)")
            return EXIT_FAILURE
        self.info(f"session {self.run_id} stopped cleanly")
        return EXIT_OK

    def _on_signal(self, signum, _frame):
        if self.stopping:
            self.escalate = True
        elif not self.stop_requested:
            self.stop_requested = signal_name(signum)

    # -- the loop
    def wait(self, predicate, timeout=None, during_stop=False):
        """Supervise until predicate() holds; False on timeout or a stop request."""
        deadline = None if timeout is None else time.monotonic() + timeout
        while True:
            self.poll()
            if predicate():
                return True
            if self.stop_requested and not during_stop:
                return False
            if deadline is not None and time.monotonic() >= deadline:
                return False
            time.sleep(TICK_S)

    def check_duration_and_escalation(self, now):
        """What every role's loop does first: --duration ends the session, a second signal
        kills everything."""
        if self.duration and not self.stop_requested and now - self.t0 >= self.duration:
            self.stop_requested = f"--duration {self.duration:g} s elapsed"
        if self.escalate and not self.escalated:
            self.kill_everything()

    def poll(self):
        now = time.monotonic()
        self.check_duration_and_escalation(now)
        for run in self.runs.values():
            if run.state == RUNNING and run.popen.poll() is not None:
                self.record_exit(run)
                self.after_unexpected_exit(run)
            elif run.state == STOPPING:
                self.advance_stop(run, now)
            elif run.state == RESPAWN_WAIT and now >= run.respawn_at and not self.stopping:
                self.start(run)

    # -- script actions
    def run_actions(self, actions):
        for action in actions:
            if self.stop_requested:
                return
            if action.verb == "run_script":
                self.run_actions(self.config.scripts[action.target].actions)
            elif action.verb == "wait_ms":
                self.wait(lambda: False, timeout=action.ms / 1000.0)
            else:
                self.run_target_action(action)

    def run_target_action(self, action):
        runs = [self.runs[c.full_name] for c in self.config.targets(action)]
        if action.verb != "wait_status":
            self.info(f"script: {action.describe()}")
        if action.target_type == "everything" and action.verb in ("stop", "restart"):
            self.stop_in_order(runs, "script")
            if action.verb == "restart":
                for run in runs:
                    self.order_start(run)
        elif action.verb != "wait_status":
            order = {"start": self.order_start, "stop": self.order_stop,
                     "restart": self.order_restart}[action.verb]
            for run in runs:
                order(run)
        status = action.wait_status
        if status:
            self.wait(lambda: all(r.reached(status) for r in runs))

    def order_start(self, run):
        if run.state == STOPPING:
            run.restart_after_stop = True
        elif run.state in (IDLE, STOPPED, FAILED):
            self.start(run)

    def order_stop(self, run, reason="script"):
        run.restart_after_stop = False
        if run.state == RESPAWN_WAIT:
            run.state = STOPPED
            self.info(f"stop {run.name}: respawn cancelled")
        elif run.state == RUNNING:
            self.begin_stop(run, reason)

    def order_restart(self, run):
        if run.state == RUNNING:
            self.begin_stop(run, "restart")
        if run.state == STOPPING:
            run.restart_after_stop = True
        else:
            self.start(run)

    # -- starting
    def start(self, run):
        run.start_count += 1
        try:
            with open(run.log_path, "ab") as log:
                run.popen = subprocess.Popen(
                    run.spec.argv, stdin=subprocess.DEVNULL, stdout=log,
                    stderr=subprocess.STDOUT, env=run.env, start_new_session=True)
        except OSError as error:
            self.record_start_failure(run, error)
            return False
        self.record_start(run)
        return True

    def record_start(self, run):
        # The child may already be writing; O_APPEND keeps both intact.
        run.write_log_line(f"start #{run.start_count} pid {run.popen.pid} "
                           f"argv {shlex.join(run.spec.argv)}")
        run.state = RUNNING
        run.started_at = time.monotonic()
        run.lives.append({"start_utc": utc_text(), "pid": run.popen.pid})
        if run not in self.start_order:
            self.start_order.append(run)
        self.info(f"start {run.name} pid {run.popen.pid} (#{run.start_count})")
        self.write_manifest()

    def record_start_failure(self, run, error):
        """A command that cannot start ends the session (its programs were checked)."""
        run.write_log_line(f"start #{run.start_count} failed: {error}")
        run.state = FAILED
        run.lives.append({"start_utc": utc_text(), "pid": None, "error": str(error)})
        self.problem(f'cmd "{run.name}" could not start {run.spec.argv[0]!r}: {error}')
        self.stop_requested = self.stop_requested or f"{run.name} failed to start"
        self.write_manifest()

    # -- exits
    def record_exit(self, run):
        code = run.popen.returncode
        uptime = time.monotonic() - run.started_at
        life = run.lives[-1]
        life.update({"exit_utc": utc_text(), "uptime_s": round(uptime, 3),
                     "exit_code": code if code >= 0 else None,
                     "exit_signal": -code if code < 0 else None})
        run.write_log_line(f"exit {exit_words(code)} after {uptime:.1f} s")
        self.write_manifest()

    def after_unexpected_exit(self, run):
        life = run.lives[-1]
        words = exit_words(run.popen.returncode)
        if run.spec.auto_respawn and not self.stopping:
            if life["uptime_s"] >= RESPAWN_RESET_UPTIME_S:
                run.backoff_index = 0
            delay = min(RESPAWN_FIRST_DELAY_S * 2 ** run.backoff_index, RESPAWN_MAX_DELAY_S)
            run.backoff_index += 1
            run.state = RESPAWN_WAIT
            run.respawn_at = time.monotonic() + delay
            self.info(f"exit {run.name} {words}; respawn in {delay:g} s")
            return
        run.state = STOPPED
        self.info(f"exit {run.name} {words}; stays stopped")
        if run.popen.returncode != 0 and not self.stopping:
            self.problem(f'cmd "{run.name}" exited with {words} and has no auto_respawn')

    # -- stopping one command
    def begin_stop(self, run, reason):
        spec = run.spec
        now = time.monotonic()
        run.state = STOPPING
        run.stop_deadline = now + spec.stop_time_allowed
        run.kill_deadline = 0.0
        run.stop_record = {"cmd": run.name, "reason": reason, "utc": utc_text(),
                           "signal": spec.stop_signal, "result": None}
        self.stop_order.append(run.stop_record)
        self.info(f"stop {run.name}: {signal_name(spec.stop_signal)} to process group "
                  f"{run.popen.pid}")
        run.signal_group(spec.stop_signal)

    def advance_stop(self, run, now):
        leader_done = run.popen.returncode is not None
        if not leader_done and run.popen.poll() is not None:
            self.record_exit(run)
            leader_done = True
        if leader_done and not group_alive(run.popen.pid):
            self.finish_stop(run, "killed" if run.kill_deadline else "exited")
        elif not run.kill_deadline:
            if now >= run.stop_deadline:
                run.kill_deadline = now + KILL_REAP_TIMEOUT_S
                run.signal_group(signal.SIGKILL)
                self.problem(f'cmd "{run.name}" still running {run.spec.stop_time_allowed} s '
                             f"after {signal_name(run.spec.stop_signal)}: sent SIGKILL")
        elif now >= run.kill_deadline:
            if not leader_done:
                self.problem(f'cmd "{run.name}" pid {run.popen.pid} did not exit after SIGKILL')
            self.finish_stop(run, "killed (processes left behind)")

    def finish_stop(self, run, result):
        run.lives[-1]["killed"] = result.startswith("killed")
        self.mark_stopped(run, result, f"stopped {run.name} ({exit_words(run.popen.returncode)}, {result})")

    def mark_stopped(self, run, result, message):
        """The end of a stop, here or on a deputy: STOPPED, recorded, and started again when a
        restart was waiting for it."""
        run.state = STOPPED
        run.stop_record["result"] = result
        self.info(message)
        self.write_manifest()
        if run.restart_after_stop and not self.stopping:
            run.restart_after_stop = False
            self.start(run)

    def kill_everything(self):
        self.escalated = True
        self.problem("second stop signal: SIGKILL to every command still running")
        for run in self.runs.values():
            if run.state == RESPAWN_WAIT:
                run.state = STOPPED
            elif run.state == RUNNING:
                self.begin_stop(run, "escalation")
            if run.state == STOPPING:
                run.stop_record["reason"] = "escalation"
                run.stop_deadline = time.monotonic()
                run.kill_deadline = time.monotonic() + KILL_REAP_TIMEOUT_S
                run.signal_group(signal.SIGKILL)

    # -- stopping many
    def stop_in_order(self, runs, reason):
        """Reverse start order, one after the other; recorders last, after a grace."""
        ordered = [r for r in reversed(self.start_order) if r in runs]
        for run in [r for r in ordered if not r.spec.is_recorder]:
            self.stop_and_wait(run, reason)
        recorders = [r for r in ordered if r.spec.is_recorder and r.active]
        if recorders and not self.escalated:
            self.info(f"waiting {RECORDER_GRACE_S:g} s before stopping the recorder(s)")
            self.wait(lambda: self.escalated, timeout=RECORDER_GRACE_S,
                      during_stop=self.stopping)
            for run in recorders:
                self.stop_and_wait(run, reason)

    def stop_and_wait(self, run, reason):
        self.order_stop(run, reason)
        self.wait(lambda: not run.active, during_stop=self.stopping)

    def stop_session(self):
        self.stopping = True
        for run in self.runs.values():
            if run.state == RESPAWN_WAIT:
                run.state = STOPPED
        active = [r for r in self.runs.values() if r.active]
        if active:
            self.info(f"session stop ({self.stop_requested or 'end of session'}): "
                      f"stopping {len(active)} command(s)")
        self.stop_in_order(list(self.runs.values()), "session")
        self.wait(lambda: not any(r.active for r in self.runs.values()), during_stop=True)

    # -- manifest
    def write_manifest(self):
        data = dict(self.meta)
        data.update({
            "run_id": self.run_id,
            "run_dir": self.run_dir,
            "script": self.script_name,
            "start_utc": self.started_utc,
            "stop_utc": self.stopped_utc,
            "state": "stopped" if self.stopped_utc else "running",
            "stop_reason": self.stop_requested,
            "start_order": [r.name for r in self.start_order],
            "stop_order": self.stop_order,
            "problems": self.problems,
            "commands": {name: run.manifest_record() for name, run in self.runs.items()},
        })
        if self.stopped_utc:
            data["exit_code"] = EXIT_FAILURE if self.problems else EXIT_OK
        write_json_atomically(os.path.join(self.run_dir, "manifest.json"), data)
