"""The deputy role (``aurora-launch --deputy NAME``): runs, respawns and stops the commands a
sheriff orders to it on PM_ORDERS, and reports them on PM_INFO, as procman's deputy does.

procman's semantics kept here: orders carry the whole wish for one deputy (commands absent from
them are stopped and removed); a new desired_runid starts or restarts a command, force_quit
stops it; orders older than 60 s are ignored; a deputy that hears no more orders keeps carrying
out the last ones (its commands keep running) -- this one also says so, once, after
--sheriff-timeout seconds; exec strings are expanded here, in this deputy's environment; what
the commands print goes out on PM_OUTPUT (read back from their logs at up to 10 Hz, bounded per
message: output_tail.py), as procman's deputy sends its commands' console output.
Processes, respawn back-off, stops and logs are the single-host session's (session.py)."""

import os
import time

from . import bus, output_tail
from .command_run import FAILED, IDLE, RESPAWN_WAIT, RUNNING, STOPPED, STOPPING, CommandRun
from .exec_words import expand_command
from .model import CommandSpec, Config
from .refused import EXIT_FAILURE, Refused
from .run_folder import utc_text
from .session import Session

DISCOVERY_S = 0.5            # procman's deputy: 0.5 s of PM_DISCOVER before taking orders
DISCOVERY_PERIOD_S = 0.2
INFO_PERIOD_S = 1.0
OUTPUT_PERIOD_S = 0.1         # the commands' new output on PM_OUTPUT at most at 10 Hz
OUTPUT_DRAIN_S = 1.0          # at the deputy's end: what is left, for at most this long
MAX_ORDERS_AGE_US = 60_000_000


def wait_status(returncode):
    """Popen's returncode as the waitpid status procman reports (exit_code of cmd_status_t)."""
    if returncode is None:
        return 0
    return -returncode if returncode < 0 else (returncode & 0xFF) << 8


def memory_of(pid):
    """(vsize, rss) bytes of one process, (0, 0) when unknown."""
    try:
        with open(f"/proc/{pid}/statm", encoding="ascii") as stream:
            pages = [int(x) for x in stream.read().split()[:2]]
    except (OSError, ValueError):
        return 0, 0
    size = os.sysconf("SC_PAGE_SIZE")
    return pages[0] * size, pages[1] * size


class DeputySession(Session):
    """A session whose commands come from a sheriff's orders instead of a file."""

    def __init__(self, deputy_id, url, run_dir, run_id, base_env, meta, args):
        super().__init__(Config("PM_ORDERS", [], {}, {}), None, run_dir, run_id, base_env,
                         meta, args)
        self.deputy_id = deputy_id
        self.url = url
        self.base_env = base_env
        self.sheriff_timeout_s = args.sheriff_timeout
        self.types = bus.load_types()
        self.bus = None
        self.counters = {"orders": 0, "orders_for_others": 0, "stale_orders": 0,
                         "info_sent": 0, "output_messages": 0, "output_bytes": 0,
                         "output_max_text_bytes": 0, "output_skipped_bytes": 0}
        self.sheriff_id = None
        self.last_orders_at = None     # monotonic time of the last orders for us
        self.sheriff_lost = False
        self.sheriff_events = []       # {"utc", "event", "sheriff", ...}
        self.removed = []              # manifest records of commands the orders dropped
        self.next_info_at = 0.0
        self.in_discovery = True
        self.conflict = None
        self.tails = {}                # log path -> LogTail (kept when a command is removed)
        self.tail_start = 0            # rotates: the first tail served in the next message
        self.next_output_at = 0.0

    # -- entry point
    def run(self):
        try:
            self.bus = bus.Bus(self.url)
        except Refused as error:
            self.error(str(error))
            return EXIT_FAILURE
        self.bus.subscribe(bus.DISCOVER, self.on_discovery)
        self.bus.subscribe(bus.INFO, self.on_info)
        self.bus.subscribe(bus.ORDERS, self.on_orders)
        previous = self.install_signal_handlers()
        try:
            self.write_manifest()
            self.info(f'deputy "{self.deputy_id}" on {self.url}; run folder {self.run_dir}')
            if not self.discover():
                return EXIT_FAILURE
            self.info(f'deputy "{self.deputy_id}" takes orders on {bus.ORDERS}')
            self.wait(lambda: False)
        finally:
            self.stop_session()
            self.drain_output()
            self.publish_info()
            self.stopped_utc = utc_text()
            self.write_manifest()
            self.restore_signal_handlers(previous)
            self.bus.close()
        return self.report_result()

    def discover(self):
        """procman's start-up: PM_DISCOVER for DISCOVERY_S; another deputy of our name aborts."""
        end = time.monotonic() + DISCOVERY_S
        while time.monotonic() < end and not self.conflict and not self.stop_requested:
            msg = self.types.discovery_t()
            msg.utime, msg.transmitter_id, msg.nonce = bus.now_utime(), self.deputy_id, os.getpid()
            self.bus.publish(bus.DISCOVER, msg.encode())
            pause_end = min(end, time.monotonic() + DISCOVERY_PERIOD_S)
            while time.monotonic() < pause_end and not self.conflict:
                self.bus.handle_pending()
                time.sleep(0.01)
        self.in_discovery = False
        if self.conflict:
            self.problem(self.conflict)
            return False
        return not self.stop_requested

    # -- the loop: the bus, the 1 Hz report, the sheriff's silence
    def poll(self):
        self.bus.handle_pending()
        super().poll()
        self.remove_dropped_commands()
        now = time.monotonic()
        if now >= self.next_output_at or (self.next_info_at == 0.0 and not self.in_discovery):
            self.publish_output()   # before a report of a change: a command's last words first
        if now >= self.next_info_at and not self.in_discovery:
            self.publish_info()
        self.check_sheriff(now)

    def check_sheriff(self, now):
        if self.last_orders_at is None or self.sheriff_lost or self.stopping:
            return
        silent_s = now - self.last_orders_at
        if silent_s < self.sheriff_timeout_s:
            return
        self.sheriff_lost = True
        running = [r.name for r in self.runs.values() if r.active]
        self.sheriff_events.append({"utc": utc_text(), "event": "sheriff lost",
                                    "sheriff": self.sheriff_id, "silent_s": round(silent_s, 1),
                                    "kept_running": running})
        self.say(f'no orders from sheriff "{self.sheriff_id}" for {silent_s:.1f} s: keeping '
                 f"{len(running)} command(s) running as last ordered"
                 + (f" ({', '.join(running)})" if running else ""))
        self.write_manifest()

    def say(self, text):
        """The deputy's own words: stdout and PM_OUTPUT (command_id "" as procman's)."""
        self.info(text)
        msg = self.types.output_t()
        msg.utime, msg.deputy_id = bus.now_utime(), self.deputy_id
        msg.num_commands, msg.command_ids, msg.text = 1, [""], [text + "\n"]
        self.bus.publish(bus.OUTPUT, msg.encode())

    # -- the commands' console output: what their logs gained, on PM_OUTPUT
    def publish_output(self, final=False):
        """One output_t with every command's new text (bounded, see output_tail); False when
        there was none."""
        self.next_output_at = time.monotonic() + OUTPUT_PERIOD_S
        if self.bus is None or self.bus.lcm is None:
            return False
        for key, run in self.runs.items():
            if run.log_path not in self.tails:
                self.tails[run.log_path] = output_tail.LogTail(key, run.log_path)
        tails = list(self.tails.values())
        if not tails:
            return False
        self.tail_start = (self.tail_start + 1) % len(tails)
        skipped = sum(t.skipped_bytes for t in tails)
        pieces = output_tail.batch(tails, self.tail_start, final=final)
        self.counters["output_skipped_bytes"] = sum(t.skipped_bytes for t in tails)
        if self.counters["output_skipped_bytes"] > skipped:
            self.write_manifest()
        for tail in tails:
            if tail.error and tail.error != tail.error_said:
                tail.error_said = tail.error
                self.say(f'cannot read the output of cmd "{tail.command_id}": {tail.error}')
        if not pieces:
            return False
        msg = self.types.output_t()
        msg.utime, msg.deputy_id = bus.now_utime(), self.deputy_id
        msg.command_ids = [command_id for command_id, _ in pieces]
        msg.text = [text for _, text in pieces]
        msg.num_commands = len(pieces)
        self.bus.publish(bus.OUTPUT, msg.encode())
        sizes = [len(text.encode("utf-8")) for text in msg.text]
        self.counters["output_messages"] += 1
        self.counters["output_bytes"] += sum(sizes)
        self.counters["output_max_text_bytes"] = max(self.counters["output_max_text_bytes"],
                                                     *sizes)
        return True

    def drain_output(self):
        """The deputy's end: what its commands printed last, at the usual pace, bounded."""
        end = time.monotonic() + OUTPUT_DRAIN_S
        while any(t.behind() for t in self.tails.values()) and time.monotonic() < end:
            if time.monotonic() >= self.next_output_at:
                self.publish_output()
            time.sleep(0.01)
        self.publish_output(final=True)

    # -- messages in
    def on_discovery(self, data):
        msg = bus.decode(self.types.discovery_t, data, self.counters)
        if msg is None:
            return
        if self.in_discovery:
            if msg.transmitter_id == self.deputy_id and msg.nonce != os.getpid():
                self.conflict = (f'another deputy "{self.deputy_id}" is on {self.url} '
                                 f"(pid {msg.nonce}); not starting a second one")
        else:
            self.next_info_at = 0.0   # a sheriff starting up: report now

    def on_info(self, data):
        if not self.in_discovery:
            return
        msg = bus.decode(self.types.deputy_info_t, data, self.counters)
        if msg is not None and msg.deputy_id == self.deputy_id:
            self.conflict = (f'another deputy "{self.deputy_id}" reports on {bus.INFO} of '
                             f"{self.url}; not starting a second one")

    def on_orders(self, data):
        if self.in_discovery or self.stopping:
            return
        orders = bus.decode(self.types.orders_t, data, self.counters)
        if orders is None:
            return
        if orders.deputy_id != self.deputy_id:
            self.counters["orders_for_others"] += 1
            return
        age_us = bus.now_utime() - orders.utime
        if age_us > MAX_ORDERS_AGE_US:
            self.counters["stale_orders"] += 1
            if self.counters["stale_orders"] == 1:
                self.say(f'ignoring stale orders from "{orders.sheriff_id}" '
                         f"({age_us / 1e6:.0f} s old): check the clocks of both hosts")
            return
        self.counters["orders"] += 1
        self.note_sheriff(orders.sheriff_id)
        changed = False
        for desired in orders.cmds:
            changed |= self.carry_out(desired)
        wanted = {d.cmd.command_id for d in orders.cmds}
        for key, run in self.runs.items():
            if key not in wanted and not getattr(run, "remove_requested", False):
                run.remove_requested = True
                self.order_stop(run, "not in the orders any more")
                changed = True
        if changed:
            self.next_info_at = 0.0

    def note_sheriff(self, sheriff_id):
        now = time.monotonic()
        if self.sheriff_lost or sheriff_id != self.sheriff_id:
            event = "sheriff back" if self.sheriff_lost else "orders from sheriff"
            silent = round(now - self.last_orders_at, 1) if self.last_orders_at else None
            self.sheriff_events.append({"utc": utc_text(), "event": event,
                                        "sheriff": sheriff_id, "silent_s": silent})
            if self.sheriff_lost:
                self.say(f'orders from sheriff "{sheriff_id}" again after {silent} s')
            else:
                self.info(f'orders from sheriff "{sheriff_id}"')
            self.write_manifest()
        self.sheriff_id = sheriff_id
        self.sheriff_lost = False
        self.last_orders_at = now

    def carry_out(self, desired):
        """One command's orders, by procman's deputy's rules; True when something changed."""
        cmd = desired.cmd
        run = self.runs.get(cmd.command_id)
        changed = False
        if run is None:
            run = self.add_command(cmd)
            changed = True
        elif run.spec.exec_str != cmd.exec_str or run.spec.group != cmd.group:
            run.spec.exec_str, run.spec.group = cmd.exec_str, cmd.group   # at the next start
            changed = True
        run.spec.auto_respawn = bool(cmd.auto_respawn)
        run.spec.stop_signal = int(cmd.stop_signal)
        run.spec.stop_time_allowed = float(cmd.stop_time_allowed)
        run.remove_requested = False
        should_run = not desired.force_quit
        run.wanted_runid = desired.desired_runid
        if run.state in (IDLE, STOPPED, FAILED, RESPAWN_WAIT):
            if should_run and run.actual_runid != desired.desired_runid:
                self.start(run)
                return True
            if not should_run and run.state == RESPAWN_WAIT:
                self.order_stop(run, "orders: force_quit")
                return True
        elif run.state == RUNNING:
            if not should_run:
                self.order_stop(run, "orders: force_quit")
                return True
            if desired.desired_runid not in (0, run.actual_runid):
                self.order_restart(run)
                return True
        elif run.state == STOPPING:
            run.restart_after_stop = should_run and desired.desired_runid not in (
                0, run.actual_runid)
        if desired.desired_runid != 0 and run.state != STOPPING:
            run.actual_runid = desired.desired_runid
        return changed

    def add_command(self, cmd):
        spec = CommandSpec(name=cmd.command_id, group=cmd.group, line=0, exec_str=cmd.exec_str,
                           exec_line=0, deputy=self.deputy_id,
                           auto_respawn=bool(cmd.auto_respawn), stop_signal=int(cmd.stop_signal),
                           stop_time_allowed=float(cmd.stop_time_allowed))
        run = CommandRun(spec, self.run_dir, self.base_env)
        run.actual_runid = 0
        run.wanted_runid = 0
        run.remove_requested = False
        run.start_error = None
        self.runs[cmd.command_id] = run
        self.info(f"new command {spec.full_name}: {cmd.exec_str}")
        return run

    def remove_dropped_commands(self):
        for key in [k for k, r in self.runs.items()
                    if getattr(r, "remove_requested", False) and not r.active]:
            run = self.runs.pop(key)
            self.removed.append(run.manifest_record())
            if run in self.start_order:
                self.start_order.remove(run)
            self.info(f"removed {run.name} (not in the orders any more)")
            self.next_info_at = 0.0

    # -- starting: the exec string is expanded here, in the deputy's environment
    def start(self, run):
        run.actual_runid = run.wanted_runid
        run.start_error = None
        try:
            expand_command(run.spec, self.base_env, f'orders of deputy "{self.deputy_id}"')
            run.env = dict(self.base_env, **run.spec.env)
        except Refused as error:
            run.start_count += 1
            self.record_start_failure(run, error)
            return False
        return super().start(run)

    def record_start_failure(self, run, error):
        """Reported (exit status 127 on PM_INFO) but the deputy goes on: the sheriff decides."""
        run.write_log_line(f"start #{run.start_count} failed: {error}")
        run.state = FAILED
        run.start_error = str(error)
        run.lives.append({"start_utc": utc_text(), "pid": None, "error": str(error)})
        self.problems.append(f'cmd "{run.name}" could not start: {error}')
        self.say(f'cmd "{run.name}" could not start: {error}')
        self.next_info_at = 0.0
        self.write_manifest()

    def record_exit(self, run):
        super().record_exit(run)
        self.next_info_at = 0.0

    def finish_stop(self, run, result):
        super().finish_stop(run, result)
        self.next_info_at = 0.0

    # -- messages out
    def publish_info(self):
        if self.bus is None or self.bus.lcm is None:
            return
        msg = self.types.deputy_info_t()
        msg.utime, msg.deputy_id = bus.now_utime(), self.deputy_id
        msg.cpu_load = min(1.0, os.getloadavg()[0] / (os.cpu_count() or 1))
        mem = read_meminfo()
        msg.phys_mem_total_bytes = mem.get("MemTotal", 0)
        msg.phys_mem_free_bytes = mem.get("MemAvailable", 0)
        msg.swap_total_bytes = mem.get("SwapTotal", 0)
        msg.swap_free_bytes = mem.get("SwapFree", 0)
        msg.cmds = [self.command_status(run) for run in self.runs.values()]
        msg.ncmds = len(msg.cmds)
        self.bus.publish(bus.INFO, msg.encode())
        self.counters["info_sent"] += 1
        self.next_info_at = time.monotonic() + INFO_PERIOD_S

    def command_status(self, run):
        status = self.types.cmd_status_t()
        status.cmd = bus.command_of(self.types, run.spec)
        alive = run.state in (RUNNING, STOPPING) and run.popen is not None
        status.pid = run.popen.pid if alive else 0
        status.actual_runid = run.actual_runid
        if run.start_error:
            status.exit_code = 127 << 8
        else:
            status.exit_code = wait_status(run.popen.returncode) if run.popen else 0
        status.cpu_usage = 0.0
        status.mem_vsize_bytes, status.mem_rss_bytes = memory_of(status.pid) if alive else (0, 0)
        return status

    # -- manifest: the single-host one plus the deputy's own part
    def write_manifest(self):
        self.meta.update({"role": "deputy", "deputy_id": self.deputy_id, "lcm_url": self.url,
                          "sheriff_id": self.sheriff_id, "sheriff_events": self.sheriff_events,
                          "counters": self.counters, "removed_commands": self.removed})
        super().write_manifest()

    def report_result(self):
        return EXIT_FAILURE if self.conflict else super().report_result()


def read_meminfo():
    values = {}
    try:
        with open("/proc/meminfo", encoding="ascii") as stream:
            for line in stream:
                name, _, rest = line.partition(":")
                words = rest.split()
                if words and words[0].isdigit():
                    values[name] = int(words[0]) * 1024
    except OSError:
        pass
    return values
