#!/usr/bin/env python3
"""./aurora bench soak [MINUTES] [--budget-s 30] [--planner P]: episodes back to back.

One real-time session of MINUTES (default 10) with every service a process over UDP multicast
and the shipped configs (camera at 30 Hz, full resolution, the shipped planner), except that
the planner runs episodes back to back (`episodes: 0`: after each episode's mesh it starts the
next one with an episode START). lcm-logger records every channel but the frames. Measured:
- RSS of each service per episode (from the previous mesh to its own): the peak, exact (each
  second the kernel's high-water mark VmHWM is read and reset through /proc/PID/clear_refs,
  so a transient between two samples counts), of the first episode against the last one's
  (growth_pct), against the session's highest, and the median peak of the last third of the
  episodes against the first third's (peak_trend_pct: the trend, not one episode's content);
  the trough (VmRSS sampled every second) of the second episode against the last one's (each
  service has just dropped the previous episode's state there): what a session keeps; the
  same for RssAnon, sampled (the heap alone, without the libraries' file pages);
- frame loss: frames the tracker never received (gaps in the camera's numbering, which also
  holds the slots the camera itself missed) over all frames of the session;
- latency percentiles from the camera's capture (every message copies its input's utime) to
  the tracker's pose, the keyframe, fusion's cloud and the plan on the bus (when lcm-logger
  received it);
- episodes completed (meshes), plans, plans on a fallback.
Prints the figures, then one JSON line: {"bench": "soak", "minutes": M, "episodes": N, ...}.
Run it in a network namespace of its own (./aurora bench soak does) so that other sessions on
this host do not share the bus.
"""
import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tests", "integration"))
from rig_session import SERVICES, URL, Session, replace  # noqa: E402

# Everything but the frames (30 Hz x ~300 KB would be ~5 GB in 10 minutes).
LOGGED = "AURORA_(OBJECT_POSE|KEYFRAME|FUSED_CLOUD|PLAN|HAND_STATE|HAND_CMD|EPISODE|STATUS|MESH|KEYFRAME_REQUEST|CLOUD_REQUEST)"
LATENCY_CHANNELS = (("pose", "AURORA_OBJECT_POSE"), ("keyframe", "AURORA_KEYFRAME"),
                    ("cloud", "AURORA_FUSED_CLOUD"), ("plan", "AURORA_PLAN"))


def rss_kb(pid, field="VmRSS:"):
    """VmRSS (all resident pages), or RssAnon: the heap and stacks alone, without the
    libraries' file pages that the kernel may drop and page in again at will."""
    try:
        with open("/proc/%d/status" % pid) as f:
            for line in f:
                if line.startswith(field):
                    return int(line.split()[1])
    except OSError:
        pass
    return None


def take_peak_kb(pid):
    """The high-water mark of RSS since the last call (VmHWM, then reset to the current RSS by
    writing 5 to clear_refs, Linux >= 4.0); None when the kernel does not let us reset it."""
    hwm = rss_kb(pid, "VmHWM:")
    try:
        with open("/proc/%d/clear_refs" % pid, "w") as f:
            f.write("5")
    except OSError:
        return None
    return hwm


def percentile(values, p):
    if not values:
        return None
    v = sorted(values)
    k = min(len(v) - 1, max(0, int(round(p / 100.0 * (len(v) - 1)))))
    return round(v[k], 1)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("minutes", nargs="?", type=float, default=10.0)
    ap.add_argument("--budget-s", type=int, default=30)
    ap.add_argument("--planner", default=None, help="strategy (default: the shipped planner.pbtxt's)")
    ap.add_argument("--bin", default=os.environ.get("AURORA_BIN", os.path.join(ROOT, "build", "bin")))
    ap.add_argument("--keep", action="store_true", help="keep the session folder (log, configs)")
    args = ap.parse_args()
    if args.minutes <= 0 or args.budget_s < 1:
        ap.error("MINUTES must be > 0 and --budget-s >= 1")
    tmp = tempfile.mkdtemp(prefix="aurora_soak_")
    cfg = os.path.join(tmp, "config")
    shutil.copytree(os.path.join(ROOT, "config"), cfg)
    planner_cfg = os.path.join(cfg, "planner.pbtxt")
    replace(planner_cfg, r"^budget_s:.*$", "budget_s: %d" % args.budget_s)
    if args.planner:
        replace(planner_cfg, r"^strategy:.*$", 'strategy: "%s"' % args.planner)
    with open(planner_cfg, "a") as f:
        f.write("\n# bench soak: episodes back to back until the session stops\nepisodes: 0\n")
    log = os.path.join(tmp, "soak.lcmlog")
    out = open(os.path.join(tmp, "services.log"), "w")
    env = dict(os.environ, AURORA_RUN_DIR=tmp)
    logger = subprocess.Popen(["lcm-logger", "--lcm-url=" + URL, "--quiet", "-c", LOGGED, log],
                              stdout=out, stderr=subprocess.STDOUT)
    time.sleep(0.5)
    procs = {}
    for name in SERVICES:
        procs[name] = subprocess.Popen(
            [os.path.join(args.bin, "aurora-" + name), "--config", os.path.join(cfg, name + ".pbtxt"),
             "--lcm-url", URL], stdout=out, stderr=subprocess.STDOUT, env=env)
    t0 = time.time()
    samples = []  # (wall time, {service: rss kB})
    peak_samples = []  # (wall time, {service: the highest RSS since the last sample, kB})
    anon_samples = []  # (wall time, {service: RssAnon kB})
    died = {}
    end = t0 + 60.0 * args.minutes
    next_print = t0 + 60
    while time.time() < end:
        time.sleep(1.0)
        now = time.time()
        samples.append((now, {n: rss_kb(p.pid) for n, p in procs.items()}))
        peak_samples.append((now, {n: take_peak_kb(p.pid) for n, p in procs.items()}))
        anon_samples.append((now, {n: rss_kb(p.pid, "RssAnon:") for n, p in procs.items()}))
        for n, p in procs.items():
            if p.poll() is not None and n not in died:
                died[n] = (now - t0, p.returncode)
        if now >= next_print:
            next_print += 60
            print("[soak] %.0f min: RSS MB %s, load %.1f" % (
                (now - t0) / 60, " ".join("%s %.0f" % (n[:3], (r or 0) / 1024.0)
                                          for n, r in samples[-1][1].items()), os.getloadavg()[0]),
                flush=True)
    load = os.getloadavg()
    for p in procs.values():
        p.send_signal(signal.SIGINT)
    for p in procs.values():
        try:
            p.wait(timeout=10)
        except subprocess.TimeoutExpired:
            p.kill()
    logger.send_signal(signal.SIGINT)
    logger.wait(timeout=10)
    out.close()

    reader = Session.__new__(Session)  # only its log readers
    reader.log = log
    # The episodes' ends: each mesh's arrival (repeats of the same mesh are answers to a
    # repeated STOP; one per episode counted by utime).
    mesh_times = []
    seen = set()
    for ts, msg in reader.events("AURORA_MESH"):
        utime = int.from_bytes(msg[8:16], "big", signed=True)
        if utime not in seen:
            seen.add(utime)
            mesh_times.append(ts * 1e-6)
    latency = {}
    for name, channel in LATENCY_CHANNELS:
        lat = []
        for ts, msg in reader.events(channel):
            utime = int.from_bytes(msg[8:16], "big", signed=True)
            if utime > 0:
                lat.append((ts - utime) * 1e-3)
        latency[name] = {"n": len(lat), "p50_ms": percentile(lat, 50), "p95_ms": percentile(lat, 95),
                         "p99_ms": percentile(lat, 99), "max_ms": round(max(lat), 1) if lat else None}

    # Each episode's window of 1 s samples: from the previous mesh to its own (the first from
    # the start). Its peak is what the episode needed; its trough, right after the services
    # dropped the previous episode's state, is what the session kept. A sample at one instant
    # (e.g. just after a mesh) would race with the services' start of the next episode.
    def window(k, n, series):
        lo = mesh_times[k - 1] if k > 0 else t0
        values = [r.get(n) for ts, r in series if lo < ts <= mesh_times[k] and r.get(n)]
        return (max(values), min(values)) if values else (None, None)

    def growth(a, b):
        return round(100.0 * (b - a) / a, 2) if a and b else None

    def mb(v):
        return round(v / 1024.0, 1) if v else None

    def median(values):
        v = sorted(values)
        return (v[(len(v) - 1) // 2] + v[len(v) // 2]) / 2.0 if v else None

    def rss_figures(series, peak_series):
        """Peaks from peak_series (exact where it holds VmHWM), troughs from series."""
        figures = {}
        for n in SERVICES:
            windows = [window(k, n, series) for k in range(len(mesh_times))]
            peaks = [window(k, n, peak_series)[0] for k in range(len(mesh_times))]
            p1, pl, tl = peaks[0], peaks[-1], windows[-1][1]
            known = [p for p in peaks if p]
            third = max(1, len(peaks) // 3)
            figures[n] = {"first_peak_mb": mb(p1), "last_peak_mb": mb(pl),
                          "growth_pct": growth(p1, pl),
                          "session_peak_mb": mb(max(known)) if known else None,
                          "session_peak_growth_pct": growth(p1, max(known)) if known else None,
                          "peak_trend_pct": growth(median([p for p in peaks[:third] if p]),
                                                   median([p for p in peaks[-third:] if p]))
                          if len(peaks) >= 3 else None,
                          "episode_peaks_mb": [mb(p) for p in peaks]}
            if len(mesh_times) >= 3:
                t2 = windows[1][1]
                figures[n].update({"second_trough_mb": mb(t2), "last_trough_mb": mb(tl),
                                   "trough_growth_pct": growth(t2, tl)})
        return figures

    exact_peaks = bool(peak_samples) and all(v is not None for _, r in peak_samples for v in r.values())
    rss = rss_figures(samples, peak_samples if exact_peaks else samples) if mesh_times else {}
    rss_anon = rss_figures(anon_samples, anon_samples) if mesh_times else {}
    summary = subprocess.run([os.path.join(args.bin, "aurora-log-summary"), log], capture_output=True,
                             text=True, timeout=300).stdout
    reader.summary = summary
    received = reader.counter("tracker", "frames_received") or 0
    missing = reader.counter("tracker", "frames_missing") or 0
    published = reader.counter("camera", "frames_published") or 0
    plans = len(reader.events("AURORA_PLAN"))
    result = {
        "bench": "soak", "minutes": args.minutes, "budget_s": args.budget_s,
        "episodes": len(mesh_times), "plans": plans,
        "fallback_plans": reader.counter("planner", "fallback_plans"),
        "frames_published": published, "frames_received": received, "frames_missing": missing,
        "frame_loss_pct": round(100.0 * missing / (received + missing), 3) if received + missing else None,
        # Of those: published but never received (the bus, the tracker's queue), and slots the
        # camera itself missed (its loop late: CPU).
        "frames_lost_after_publication": published - received,
        "frames_lost_after_publication_pct": round(100.0 * (published - received) / published, 3) if published else None,
        "camera_slots_missed": max(0, missing - (published - received)),
        "rss_mb_each_minute": {n: [round((r.get(n) or 0) / 1024.0, 1) for ts, r in samples[59::60]]
                               for n in SERVICES},
        "rss_peaks": "VmHWM, exact" if exact_peaks else "VmRSS sampled each second",
        "rss": rss, "rss_anon": rss_anon, "latency_ms": latency, "services_died": died,
        "load_avg_1_5_15": [round(x, 1) for x in load], "cpus": os.cpu_count(),
    }
    print("episodes %d (meshes), plans %d, fallback plans %s; frames %d published, %d received, "
          "%d missing (%.3f %%: %d published and not received, %d slots the camera missed)" % (
              len(mesh_times), plans, result["fallback_plans"], published, received, missing,
              result["frame_loss_pct"] or 0, published - received, result["camera_slots_missed"]))
    for label, figures in (("RSS", rss), ("RssAnon", rss_anon)):
        for n, r in figures.items():
            print("%-7s %-8s peak of the first episode %6s MB, of the last %6s MB (%s %%), of the "
                  "session %6s MB (%s %%), median of the last third against the first %s %%; "
                  "trough of the 2nd episode %s MB, of the last %s MB (%s %%)"
                  % (label, n, r["first_peak_mb"], r["last_peak_mb"], r["growth_pct"],
                     r["session_peak_mb"], r["session_peak_growth_pct"], r["peak_trend_pct"],
                     r.get("second_trough_mb"), r.get("last_trough_mb"), r.get("trough_growth_pct")))
    for name, l in latency.items():
        print("latency camera -> %-8s n %6d  p50 %s  p95 %s  p99 %s ms" % (
            name, l["n"], l["p50_ms"], l["p95_ms"], l["p99_ms"]))
    if died:
        print("services that died: %s" % died)
    if args.keep:
        print("kept: %s" % tmp)
    else:
        shutil.rmtree(tmp, ignore_errors=True)
    print(json.dumps(result))
    return 0 if mesh_times and not died else 1


if __name__ == "__main__":
    sys.exit(main())
