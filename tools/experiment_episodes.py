"""Paired in-process episodes: one `aurora-run --in-process` per (planner, object, seed).

Shared by tools/aurora-experiment (the generic batch) and tools/aurora-experiments (the
paper's experiments by name), so that both run episodes the same way and one's folders can
be resumed by the other: an episode is DIR/<planner>/<object>-s<seed>/, and one whose
report.json exists is not run again.
"""
import os
import statistics
import subprocess
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass, field


def parse_seeds(text):
    """'1-4' or '1,3,5' or '1-3,7' -> [1, 2, 3, 4]. @raises ValueError naming the text."""
    out = []
    for part in text.split(","):
        part = part.strip()
        if not part:
            continue
        if "-" in part:
            a, b = part.split("-")
            lo, hi = int(a), int(b)
            if hi < lo:
                raise ValueError(f"seed range '{part}' runs backwards")
            out.extend(range(lo, hi + 1))
        else:
            out.append(int(part))
    if not out:
        raise ValueError(f"no seeds in '{text}'")
    return out


def split_object(obj, default_size):
    """'FILE@0.08' -> ('FILE', 0.08); 'cube' -> ('cube', default_size)."""
    if "@" in obj:
        path, size = obj.rsplit("@", 1)
        return path, float(size)
    return obj, default_size


def object_label(obj):
    """The object's name in folders and tables: a built-in name, or a mesh file's stem."""
    path, _ = split_object(obj, 0)
    return os.path.splitext(os.path.basename(path))[0]


@dataclass
class Episode:
    """One episode of a batch. `planner` is the label (folder, table row); `strategy` and
    `options_text` what aurora-run gets (--planner, --planner-options)."""
    planner: str
    obj: str
    seed: int
    strategy: str = ""
    options_text: str = ""
    rollouts: bool = False
    budget_s: float = 30
    object_size_m: float = 0
    true_poses: bool = False
    config_dir: str = ""  # aurora-run --config-dir; empty: the shipped configs
    extra: dict = field(default_factory=dict)  # what a table needs to know (condition, group)

    def folder(self, root):
        return os.path.join(root, self.planner, f"{object_label(self.obj)}-s{self.seed}")


# aurora-run --wall-limit-s for every episode (None: aurora-run's default, 300 s in process);
# a loaded or niced machine needs more (aurora-experiments --wall-limit-s).
WALL_LIMIT_S = None


def episode_command(bin_dir, ep, out):
    path, size = split_object(ep.obj, ep.object_size_m)
    cmd = [os.path.join(bin_dir, "aurora-run"), "--object", path, "--planner", ep.strategy or ep.planner,
           "--seed", str(ep.seed), "--budget-s", f"{ep.budget_s:g}", "--object-size-m", f"{size:g}",
           "--in-process", "--out", out]
    if ep.options_text:
        cmd += ["--planner-options", ep.options_text]
    if ep.rollouts:
        cmd.append("--rollouts")
    if ep.true_poses:
        cmd.append("--true-poses")
    if ep.config_dir:
        cmd += ["--config-dir", ep.config_dir]
    if WALL_LIMIT_S:
        cmd += ["--wall-limit-s", f"{WALL_LIMIT_S:g}"]
    return cmd


def run_episode(bin_dir, root, ep):
    """Runs `ep` into ep.folder(root) unless its report.json is there.
    Returns (report_path or None, error text or None, ran: bool, summary line)."""
    out = ep.folder(root)
    report = os.path.join(out, "report.json")
    if os.path.exists(report):
        return report, None, False, ""
    os.makedirs(os.path.dirname(out), exist_ok=True)
    r = subprocess.run(episode_command(bin_dir, ep, out), capture_output=True, text=True)
    if r.returncode != 0 or not os.path.exists(report):
        why = (r.stderr.strip() or r.stdout.strip() or f"exit {r.returncode}")[-400:]
        return None, why, True, ""
    return report, None, True, r.stdout.strip().splitlines()[-1] if r.stdout.strip() else ""


def format_duration(s):
    s = int(round(s))
    if s >= 3600:
        return f"{s // 3600}h{s % 3600 // 60:02d}m"
    if s >= 60:
        return f"{s // 60}m{s % 60:02d}s"
    return f"{s}s"


class Progress:
    """'[#####.....] 12/40 episodes (3 failed), 4m10s elapsed, ETA 9m40s' on one line.

    The ETA is from the episodes this run actually ran (resumed ones cost nothing), by their
    mean wall time and the number of workers; before the first one ends it is unknown."""

    def __init__(self, total, jobs, stream=None, width=30):
        self.total, self.jobs, self.width = total, max(1, jobs), width
        self.stream = stream if stream is not None else sys.stderr
        self.done = self.failed = self.ran = 0
        self.ran_s = 0.0
        self.t0 = time.monotonic()
        self.lock = threading.Lock()
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()

    def eta_s(self):
        if self.ran == 0:
            return None
        left = self.total - self.done
        return self.ran_s / self.ran * left / self.jobs

    def line(self):
        filled = self.width * self.done // self.total if self.total else self.width
        eta = self.eta_s()
        text = (f"[{'#' * filled}{'.' * (self.width - filled)}] {self.done}/{self.total} episodes"
                + (f" ({self.failed} failed)" if self.failed else "")
                + f", {format_duration(time.monotonic() - self.t0)} elapsed, ETA "
                + ("?" if eta is None else format_duration(eta)))
        return text

    def step(self, ran, wall_s, failed, note=""):
        with self.lock:
            self.done += 1
            self.failed += 1 if failed else 0
            if ran:
                self.ran += 1
                self.ran_s += wall_s
            text = self.line()
            if not ran and not failed and not self.tty and self.done < self.total:
                return  # a resumed episode: no line of its own in a log
            if note:
                # the episode's own summary above the bar, so that the bar stays last
                self.stream.write(("\r\033[K" if self.tty else "") + note + "\n")
            self.stream.write(("\r\033[K" + text) if self.tty else text + "\n")
            if self.tty and self.done == self.total:
                self.stream.write("\n")
            self.stream.flush()


def run_batch(bin_dir, root, episodes, jobs, progress=None, on_result=None):
    """Runs every episode (resumable), `jobs` at a time. Returns ({index: report path},
    [failure text]). on_result(index, report) is called as each one ends."""
    progress = progress or Progress(len(episodes), jobs)
    reports, failures = {}, []

    def one(i):
        t = time.monotonic()
        report, error, ran, line = run_episode(bin_dir, root, episodes[i])
        return i, report, error, ran, time.monotonic() - t, line

    with ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
        futures = [pool.submit(one, i) for i in range(len(episodes))]
        for future in as_completed(futures):
            i, report, error, ran, wall_s, line = future.result()
            ep = episodes[i]
            if error:
                failures.append(f"{ep.planner} {object_label(ep.obj)} seed {ep.seed}: {error}")
                line = f"FAILED {ep.planner} {object_label(ep.obj)} seed {ep.seed}: {error}"
            else:
                reports[i] = report
                if on_result:
                    on_result(i, report)
            progress.step(ran, wall_s, error is not None, line)
    failures.sort()
    return reports, failures


def mean(values):
    values = [v for v in values if v is not None]
    return statistics.fmean(values) if values else None
