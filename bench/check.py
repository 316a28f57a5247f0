#!/usr/bin/env python3
"""Host-side checks of the vcan bench's recordings (run.sh calls this).

  check.py --build BUILD --out OUT [--plot] SCENARIO...

OUT/results/NAME/ holds what bench/guest.sh recorded. Every recording
is decoded through the DBC by `airbrake dbc decode` (dbc/airbrake.dbc); the
references come from the offline tools of the same build: `airbrake response`
and `airbrake sim` on the pedal profile's CSV (from the played log), `airbrake replay` on
the pedal log.

Timing tolerance (tol_t). The bench differs from the offline model only in
time. Model time tracks the clock (rt.h: a late cycle steps the model for all
the time that passed), so the bench's values are those of a time-shifted input:
  - a pedal frame reaches the node off its schedule (canplayer and the
    kernel under emulation), measured on the kernel receive timestamps in
    the node's record: p99 spread, around the schedule's origin on the bus,
    of the frames that change the pedal value (schedule_origin; 0 when the
    reference itself was computed from the received frames);
  - the node reads the frame at its next cycle, up to one wake-up latency
    late, and an output frame is stamped when its cycle ran, up to one wake-up
    latency after the model time of its values: 2 x p99 wake-up latency
    (the node's stats JSON);
  - 1 ms, the tick.
tol_t is capped at TOL_T_MAX_S: a run that jittery cannot be judged and fails.
Pressures are compared in a window: a bench value at time t must lie within
the reference's range over [t - tol_t, t + tol_t], widened by TOL_P_CURVE_KPA.
"""
import argparse
import csv
import io
import json
import math
import os
import re
import subprocess
import sys


def _hil_tx_ids():
    """The node's output messages: every BO_ of dbc/airbrake.dbc sent by HIL
    (29-bit IDs without the extended flag), so a new output cannot be missed."""
    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "dbc", "airbrake.dbc")
    ids = set()
    for line in open(path, encoding="utf-8"):
        m = re.match(r"BO_ (\d+) \w+: *\d+ +HIL\s*$", line)
        if m:
            ids.add(int(m.group(1)) & 0x1FFFFFFF)
    return ids


HIL_TX_IDS = _hil_tx_ids()

# Half of the 0.1 s step R13 rounds response times to: a bench that cannot
# place a response time within that is no use for an R13 check.
TOL_T_MAX_S = 0.050
# Codec quantisation 0.025 kPa, plus the model's own difference between one
# step of n ms (a late cycle) and n steps of 1 ms (tests/rt: < 0.1 kPa).
TOL_P_KPA = 0.5
# Whole curves (application and release) are compared with a wider pressure
# tolerance: the first 0.1 s of an application is the valves' transient (the
# front chamber overshoots to about 45 kPa at 0.045 s), and its amplitude
# depends on how the pedal's steps are spaced, not only on when they come. On
# the bench each step takes effect up to one wake-up latency after its kernel
# timestamp (a late cycle steps the model over the missed time with the new
# value), so even against the received frames the transient differs a little:
# up to 2.4 kPa seen (wake-up p99 8 ms). 3 kPa is 0.45 % of the settled
# chamber pressure. Settled pressures keep TOL_P_KPA.
TOL_P_CURVE_KPA = 3.0
OUT_PERIOD_S = 0.005   # HIL_Pressures1 GenMsgCycleTime
STATUS_PERIOD_S = 0.020  # HIL_Status GenMsgCycleTime
PEDAL_PERIOD_S = 0.010
PEDAL_ID = 0x0CFF10F9
MARK_ID = 0x7FE
RT_DEFAULT_MAX_CATCHUP_S = 0.100  # rt.h RT_DEFAULT_MAX_CATCHUP_US: a later wake-up drops model time
RT_HIST_US = 20000  # rt.h: latency histogram range; beyond it one overflow bin
P1 = "HIL_Pressures1"
ST = "HIL_Status"
LINE = re.compile(r"^\((\d+\.\d+)\) (\S+) ([0-9A-Fa-f]+)(##?)([0-9A-Fa-f]*|R)( [RT])?$")

failures = []   # (scenario, what, timing): timing = the check depends on tol_t
figures = []
unbounded = set()  # scenarios whose run was too jittery for tol_t (the gate failed)
CUR = [""]


def ok(cond, what, timing=False):
    print("  %s %s" % ("ok  " if cond else "FAIL", what))
    if not cond:
        failures.append((CUR[0], what, timing))
    return cond


def verdict(name):
    """pass; fail; or unjudgeable: the run's timing could not be bounded and
    every failed check is one that depends on that bound (run.sh runs it again)."""
    f = [x for x in failures if x[0] == name]
    if not f:
        return "pass"
    if name in unbounded and all(x[2] for x in f):
        return "unjudgeable"
    return "fail"


def fig(name, value):
    figures.append((name, value))


def raw_frames(path):
    """(t, id, data_hex, kind, dir) of every line of a candump -L log."""
    out = []
    with open(path) as f:
        for line in f:
            m = LINE.match(line.rstrip("\n"))
            if not m:
                continue
            kind = "fd" if m.group(4) == "##" else ("rtr" if m.group(5) == "R" else "can")
            out.append((float(m.group(1)), int(m.group(3), 16), m.group(5), kind,
                        (m.group(6) or "").strip()))
    return out


class Tools:
    def __init__(self, build, top):
        self.airbrake = os.path.join(build, "airbrake")
        self.dbc = os.path.join(top, "dbc", "airbrake.dbc")

    def run(self, *args):
        r = subprocess.run([self.airbrake] + list(args), capture_output=True, text=True)
        if r.returncode != 0:
            raise RuntimeError("airbrake %s: exit %d: %s" % (" ".join(args), r.returncode, r.stderr.strip()))
        return r.stdout

    def decode(self, log, dbc=None):
        """rows: (t, message, {'SIG': value}) through `airbrake dbc decode`."""
        text = self.run("dbc", "decode", dbc or self.dbc, log)
        rd = csv.reader(io.StringIO(text))
        head = next(rd)
        names = [h.split(" [")[0] for h in head]
        rows = []
        for r in rd:
            msg = r[3]
            vals = {}
            for i in range(4, len(r)):
                if r[i] != "" and names[i].startswith(msg + "."):
                    vals[names[i][len(msg) + 1:]] = float(r[i])
            rows.append((float(r[0]), msg, vals))
        return rows

    def sim(self, pedal_csv, out_csv, duration_s=4.5):
        self.run("sim", "--pedal", "csv:" + pedal_csv, "--duration", "%g" % duration_s, "--out", out_csv)
        t, f, r, ped = [], [], [], []
        with open(out_csv) as fh:
            rows = [l for l in fh if not l.startswith("#")]
        for row in csv.DictReader(rows):
            t.append(float(row["t_s"]))
            ped.append(float(row["pedal_pct"]))
            f.append(float(row["P_f_bar"]) * 100.0)
            r.append(float(row["P_r_bar"]) * 100.0)
        return t, f, r, ped

    def response(self, pedal_csv):
        return json.loads(self.run("response", "--pedal", "csv:" + pedal_csv, "--json"))


class Run:
    def __init__(self, out, name, tools):
        self.name = name
        self.d = os.path.join(out, "results", name)
        self.tools = tools
        self.rc = {}
        with open(os.path.join(self.d, "rc")) as f:
            for line in f:
                p = line.split()
                if len(p) >= 2:
                    self.rc.setdefault(p[0], []).append(p[1:])
        self.marks = []
        with open(os.path.join(self.d, "marks")) as f:
            for line in f:
                p = line.split()
                self.marks.append((p[0], int(p[1])))
        self.stats = None
        sp = os.path.join(self.d, "stats.json")
        if os.path.exists(sp):
            with open(sp) as f:
                self.stats = json.load(f)
        self.hil_log = os.path.join(self.d, "hil.log")
        self.bus_log = os.path.join(self.d, "bus.log")
        self.raw = raw_frames(self.hil_log) if os.path.exists(self.hil_log) else []
        self.bus = raw_frames(self.bus_log) if os.path.exists(self.bus_log) else []
        self.rows = tools.decode(self.hil_log) if os.path.exists(self.hil_log) else []

    def mark_time(self, name):
        idx = [i for n, i in self.marks if n == name]
        if not idx:
            raise KeyError("no mark %s" % name)
        data = "%02X" % idx[0]
        for src in (self.raw, self.bus):
            for t, fid, d, _, _ in src:
                if fid == MARK_ID and d == data:
                    return t
        raise KeyError("mark %s (7FE#%s) not on the bus" % (name, data))

    def markers_seen_by_node(self):
        return sum(1 for _, fid, _, _, dr in self.raw if fid == MARK_ID and dr == "R")

    def pedal_rx(self):
        """(t, travel %) of the valid pedal frames the node received: 8 bytes,
        checksum right, travel in range (the bad ones of badtraffic are left
        out; they are counted by the node, see check_badtraffic)."""
        out = []
        for t, fid, d, kind, dr in self.raw:
            if fid != PEDAL_ID or dr != "R" or kind != "can" or len(d) != 16:
                continue
            b = bytes.fromhex(d)
            travel = (b[2] | b[3] << 8) * 0.0025
            if sum(b[:7]) & 0xFF == b[7] and travel <= 100.0:
                out.append((t, travel))
        return out

    def series(self, msg, sig):
        return [(t, v[sig]) for t, m, v in self.rows if m == msg and sig in v]

    def hil_exit_ok(self):
        return self.rc.get("hil") == [["0"]]


def onset(pedal):
    for t, p in pedal:
        if p > 0:
            return t
    raise ValueError("no pedal frame with travel > 0 in the recording")


def schedule_origin(pedal, t_on):
    """Where the pedal profile's t = 0 lies on the bus clock, and how far the
    frames that change the pedal stray from their schedule (s). The k-th
    pressed frame was scheduled at origin + k x 10 ms; d_k = t_k - k x 10 ms;
    origin = median(d) (robust to a late or early first frame, which would
    shift every time measured from it); spread = p99 |d_k - origin| over the
    frames whose value differs from the one before: a late frame that repeats
    the last value changes nothing the model sees."""
    d, changes = [], []
    k = 0
    prev = None
    for t, p in pedal:
        if t < t_on:
            prev = p
            continue
        d.append(t - k * PEDAL_PERIOD_S)
        if p != prev:
            changes.append(d[-1])
        prev = p
        k += 1
    if not d:
        return t_on, 0.0
    origin = sorted(d)[len(d) // 2]
    e = sorted(abs(x - origin) for x in changes)
    return origin, (e[min(len(e) - 1, int(0.99 * len(e)))] if e else 0.0)


def tol_time(run, t_on, pedal, received=False):
    """(tol_t, t0): tol_t of the module's docstring and the bench time that
    is t = 0 of the reference. received=True: the reference was computed from
    the frames the node received, t = 0 at the first pressed one (t_on), and
    their lateness is already in it. Otherwise the reference is the profile
    as scheduled: t = 0 at the schedule's origin on the bus (schedule_origin)
    and the frames' spread around it enters tol_t."""
    lat = run.stats["latency"]["p99_us"] * 1e-6
    if run.stats["latency"]["p99_us"] >= RT_HIST_US:
        # p99 in the node's overflow bin: only known to be >= 20 ms
        unbounded.add(run.name)
        ok(False, "%s: wake-up latency p99 beyond the node's %d us histogram: the bench cannot bound the timing"
           % (run.name, RT_HIST_US), timing=True)
    t0, pl = (t_on, 0.0) if received else schedule_origin(pedal, t_on)
    tol = 0.001 + pl + 2 * lat
    print("  tol_t = 1 ms + p99 spread of the pedal changes %.1f ms%s + 2 x wake-up p99 %.1f ms = %.1f ms (cap %.0f ms)%s"
          % (pl * 1e3, " (reference from the received frames)" if received else "", lat * 1e3, tol * 1e3, TOL_T_MAX_S * 1e3,
             "" if received else "; t = 0 at the schedule's origin, %+.1f ms from the first pressed frame" % ((t0 - t_on) * 1e3)))
    fig("%s.tol_t_%s_ms" % (run.name, "received" if received else "profile"), round(tol * 1e3, 1))
    if tol > TOL_T_MAX_S:
        unbounded.add(run.name)
    ok(tol <= TOL_T_MAX_S, "%s: timing tolerance %.1f ms within the %.0f ms the bench can judge"
       % (run.name, tol * 1e3, TOL_T_MAX_S * 1e3), timing=True)
    return min(tol, TOL_T_MAX_S), t0


def crossing(series, t_from, level):
    """First time (linear interpolation between frames) series rises to level after t_from."""
    prev = None
    for t, v in series:
        if t < t_from:
            prev = (t, v)
            continue
        if v >= level:
            if prev is None or prev[1] >= level:
                return t
            t0, v0 = prev
            return t0 + (level - v0) * (t - t0) / (v - v0)
        prev = (t, v)
    return None


def falling(series, t_from, level):
    prev = None
    for t, v in series:
        if t < t_from:
            prev = (t, v)
            continue
        if v <= level:
            if prev is None or prev[1] <= level:
                return t
            t0, v0 = prev
            return t0 + (v0 - level) * (t - t0) / (v0 - v)
        prev = (t, v)
    return None


def ref_window(rt, rv, t, tol):
    """min, max of the reference (rt ascending, dt 1 ms) over [t - tol, t + tol]."""
    import bisect
    i0 = max(0, bisect.bisect_left(rt, t - tol) - 1)
    i1 = min(len(rt), bisect.bisect_right(rt, t + tol) + 1)
    seg = rv[i0:i1]
    if not seg:
        raise ValueError("t = %.3f s is outside the reference (%.3f..%.3f s)" % (t, rt[0], rt[-1]))
    return min(seg), max(seg)


def compare_curve(label, bench, t_on, rt, rv, tol_t, t_max, tol_p=TOL_P_CURVE_KPA):
    """Every bench frame within the reference's window; returns worst excess (kPa)."""
    worst, worst_t, n = 0.0, None, 0
    maxdev = 0.0
    for t, v in bench:
        x = t - t_on
        if x < -0.2 or x > t_max:
            continue
        lo, hi = ref_window(rt, rv, x, tol_t)
        ex = max(lo - tol_p - v, v - hi - tol_p, 0.0)
        n += 1
        if ex > worst:
            worst, worst_t = ex, x
        mid = interp(rt, rv, x)
        maxdev = max(maxdev, abs(v - mid))
    ok(n > 0 and worst == 0.0, timing=True, what=
       "%s: %d frames within the reference +-%.1f ms, +-%.1f kPa (worst excess %.2f kPa%s; largest plain difference %.1f kPa)"
       % (label, n, tol_t * 1e3, tol_p, worst, "" if worst_t is None else " at t=%.3f s" % worst_t, maxdev))
    return worst


def interp(rt, rv, x):
    import bisect
    i = bisect.bisect_left(rt, x)
    if i <= 0:
        return rv[0]
    if i >= len(rt):
        return rv[-1]
    t0, t1 = rt[i - 1], rt[i]
    return rv[i - 1] + (rv[i] - rv[i - 1]) * (x - t0) / (t1 - t0) if t1 > t0 else rv[i]


def mean_between(series, a, b):
    v = [p for t, p in series if a <= t <= b]
    return sum(v) / len(v) if v else float("nan")


def intervals(ts):
    d = sorted(b - a for a, b in zip(ts, ts[1:]))
    if not d:
        return {"n": 0}
    q = lambda x: d[min(len(d) - 1, int(x * len(d)))]
    return {"n": len(d), "p50_ms": q(0.5) * 1e3, "p99_ms": q(0.99) * 1e3, "max_ms": d[-1] * 1e3}


def stats_line(run):
    s = run.stats
    print("  node: %d cycles, %d overruns (%d missed ticks), wake-up p50 %d / p99 %d / p99.9 %d / max %.0f us, "
          "compute p99 %d us, pedal->frame p50 %d / p99 %d us"
          % (s["cycles"], s["overruns"], s["missed_ticks"], s["latency"]["p50_us"], s["latency"]["p99_us"],
             s["latency"]["p999_us"], s["latency"]["max_us"], s["compute"]["p99_us"],
             s["input_to_output"]["p50_us"], s["input_to_output"]["p99_us"]))
    fig("%s.wakeup_p99_us" % run.name, s["latency"]["p99_us"])
    fig("%s.wakeup_max_us" % run.name, round(s["latency"]["max_us"]))
    fig("%s.overruns" % run.name, s["overruns"])


def common(run, timeouts, tmo_s=0.5, intended=None):
    """Checks every node run gets. timeouts: the input timeouts the scenario
    causes while its pedal log plays (the one after its end is added here); tmo_s: the node's
    --input-timeout-ms; intended: (t_from, t_to) of a gap the scenario makes.
    A gap in the bench's own pedal frames (canplayer starved by the machine)
    that comes within the node's wake-up max of tmo_s makes a timeout
    legitimately possible: the run's timing is then unbounded (see verdict)."""
    ok(run.hil_exit_ok(), "%s: airbrake hil exited 0 after SIGTERM (got %s)" % (run.name, run.rc.get("hil")))
    ok(run.stats is not None, "%s: stats JSON written" % run.name)
    if run.stats is None:
        return False
    stats_line(run)
    s = run.stats
    ok(s["record_dropped"] == 0 and s["record_pushed"] == s["record_written"],
       "%s: recording complete (%d pushed, %d written, %d dropped)"
       % (run.name, s["record_pushed"], s["record_written"], s["record_dropped"]))
    stalled = s["latency"]["max_us"] * 1e-6 > RT_DEFAULT_MAX_CATCHUP_S
    if stalled:
        unbounded.add(run.name)
    ok(s["dropped_model_us"] == 0 and not s["model_fault"],
       "%s: model time tracked the clock (dropped %d us, fault %s; longest wake-up %.0f ms, catch-up limit %.0f ms)"
       % (run.name, s["dropped_model_us"], s["model_fault"], s["latency"]["max_us"] / 1e3, RT_DEFAULT_MAX_CATCHUP_S * 1e3),
       timing=stalled)
    ts = [t for t, _ in run.pedal_rx()]
    margin = s["latency"]["max_us"] * 1e-6 + 0.001
    gaps = [(b - a, a) for a, b in zip(ts, ts[1:])
            if not (intended and a <= intended[0] and b >= intended[1])]
    worst = max(gaps) if gaps else (0.0, 0.0)
    fig("%s.pedal_gap_max_ms" % run.name, round(worst[0] * 1e3, 1))
    irregular = worst[0] >= tmo_s - margin
    if irregular:
        unbounded.add(run.name)
        print("  note: the bench's pedal frames had a %.0f ms gap (node timeout %.0f ms, wake-up max %.0f ms): "
              "a timeout there is the node doing its job" % (worst[0] * 1e3, tmo_s * 1e3, margin * 1e3))
    # after the last pedal frame the node times out once more if it ran on
    # long enough (its last frame sent tells how long); within the wake-up
    # margin of tmo_s either is right
    last_tx = max((t for t, _, _, _, dr in run.raw if dr == "T"), default=0.0)
    tail = last_tx - ts[-1] if ts else 0.0
    lo = timeouts + (1 if tail > tmo_s + margin else 0)
    hi = timeouts + (1 if tail >= tmo_s - margin else 0)
    ok(lo <= s["input_timeouts"] <= hi,
       "%s: %d input timeout(s), %s expected (%d planned; node ran %.0f ms after the last pedal frame, timeout %.0f ms; "
       "longest unplanned gap between pedal frames %.0f ms)"
       % (run.name, s["input_timeouts"], str(lo) if lo == hi else "%d..%d" % (lo, hi), timeouts, tail * 1e3, tmo_s * 1e3,
          worst[0] * 1e3), timing=irregular)
    return True


# ---------------------------------------------------------------- scenarios

def log_pedal(path):
    """(t, travel %) of the valid pedal frames of a pedal log the bench plays
    (pedal_logs.sh): the profile as scheduled."""
    out = []
    for line in open(path):
        ts, _, frame = line.split()
        fid, d = frame.split("#")
        b = bytes.fromhex(d)
        if int(fid, 16) == PEDAL_ID and len(b) == 8 and sum(b[:7]) & 0xFF == b[7]:
            out.append((float(ts.strip("()")), (b[2] | b[3] << 8) * 0.0025))
    return out


def staircase_csv(pedal, t_on, path):
    """The pedal as the node received it (kernel timestamps of its record) as
    a staircase CSV for airbrake response|sim, t = 0 at the onset."""
    with open(path, "w") as f:
        f.write("t_s,pedal_pct\n")
        prev = None
        for t, p in pedal:
            x = t - t_on
            if x < 0:
                continue
            if prev is not None and p != prev:
                f.write("%.6f,%.4f\n" % (x - 1e-6, prev))
            f.write("%.6f,%.4f\n" % (x, p))
            prev = p
        f.write("%.6f,%.4f\n" % (pedal[-1][0] - t_on + 5.0, prev))


def check_apply(run, tools, out, plot):
    if not common(run, 0):
        return
    pedal = run.pedal_rx()
    t_on = onset(pedal)
    front = run.series(P1, "ChamberPressFront")
    rear = run.series(P1, "ChamberPressRear")
    ref = {}
    # two references: the pedal profile as scheduled (the played log, pedal_logs.sh), and as the
    # node received it (its record), with the tolerance of each
    rcsv = os.path.join(out, "apply.received.csv")
    staircase_csv(pedal, t_on, rcsv)
    played = log_pedal(os.path.join(out, "apply.log"))
    pcsv0 = os.path.join(out, "apply.csv")
    staircase_csv(played, onset(played), pcsv0)
    for key, pcsv, received in (("profile", pcsv0, False), ("received", rcsv, True)):
        print("  reference: the pedal %s" % ("profile as scheduled" if not received else "as the node received it"))
        tol, t0 = tol_time(run, t_on, pedal, received=received)
        resp = tools.response(pcsv)
        st, sf, sr, _ = tools.sim(pcsv, os.path.join(out, "apply.sim.%s.csv" % key))
        thr = resp["threshold_bar"] * 100.0
        for name, ser in (("front", front), ("rear", rear)):
            tb = crossing(ser, t0, thr)
            ts = resp[name]["response_time_s"]
            if not ok(tb is not None, "apply: %s reaches %.1f kPa (75 %% of cut-in) on the bus" % (name, thr)):
                continue
            rb = tb - t0
            fig("apply.%s_response_bench_%s_s" % (name, key), round(rb, 4))
            fig("apply.%s_response_offline_%s_s" % (name, key), round(ts, 4))
            ok(abs(rb - ts) <= tol, "apply: %s response time %.4f s on the bench, %.4f s offline (difference %+.1f ms, tolerance %.1f ms)"
               % (name, rb, ts, (rb - ts) * 1e3, tol * 1e3), timing=True)
        tp = TOL_P_CURVE_KPA
        compare_curve("apply: front over application and release", front, t0, st, sf, tol, 3.9, tp)
        compare_curve("apply: rear over application and release", rear, t0, st, sr, tol, 3.9, tp)
        ref[key] = (resp, st, sf, sr, tol, t0)
    resp, st, sf, sr, tol, t_on = ref["profile"]
    thr = resp["threshold_bar"] * 100.0
    # settled: last 0.5 s of the hold (hold ends 2.2 s after onset)
    a, b = 1.6, 2.1
    for name, ser, sv in (("front", front, sf), ("rear", rear, sr)):
        mb = mean_between([(t - t_on, v) for t, v in ser], a, b)
        ms = mean_between(list(zip(st, sv)), a, b)
        fig("apply.%s_settled_kpa" % name, round(mb, 2))
        ok(abs(mb - ms) <= TOL_P_KPA, "apply: %s settled %.2f kPa on the bench, %.2f kPa offline (mean over %.1f-%.1f s; tolerance %.1f kPa)"
           % (name, mb, ms, a, b, TOL_P_KPA))
    # release: back down
    for name, ser, sv in (("front", front, sf), ("rear", rear, sr)):
        settled = mean_between([(t - t_on, v) for t, v in ser], a, b)
        tb = falling(ser, t_on + 2.2, 0.1 * settled)
        tsim = falling(list(zip(st, sv)), 2.2, 0.1 * settled)
        end = [v for t, v in ser if t - t_on > 3.7]
        if ok(tb is not None and tsim is not None, "apply: %s falls below 10 %% of settled after release" % name):
            ok(abs((tb - t_on) - tsim) <= tol, "apply: %s release to 10 %% at %.4f s on the bench, %.4f s offline (tolerance %.1f ms)"
               % (name, tb - t_on, tsim, tol * 1e3), timing=True)
            fig("apply.%s_release10_bench_s" % name, round(tb - t_on - 2.2, 4))
        ok(end and max(end) < 0.02 * settled, "apply: %s %.2f kPa at the end (< 2 %% of settled)" % (name, max(end) if end else float("nan")))
    if plot:
        res = {}
        for key in ("profile", "received"):
            r_, _, _, _, _, t0 = ref[key]
            for name, ser in (("front", front), ("rear", rear)):
                tb = crossing(ser, t0, thr)
                if tb is not None:
                    res[(key, name)] = (tb - t0, r_[name]["response_time_s"])
        show_plot(front, rear, t_on, st, sf, sr, pedal, thr, res)


def show_plot(front, rear, t_on, st, sf, sr, pedal, thr, res):
    print()
    print("Chamber pressures on CAN (HIL_Pressures1, decoded through dbc/airbrake.dbc) beside the offline model")
    print("t = 0 at the pedal profile's start on the bus (see check.py schedule_origin); every 100 ms (kPa gauge)")
    print("   t_s  pedal_%   front_bus  front_offline   rear_bus  rear_offline")
    fr = [(t - t_on, v) for t, v in front]
    rr = [(t - t_on, v) for t, v in rear]
    pp = [(t - t_on, v) for t, v in pedal]

    def at(ser, x):
        best = min(ser, key=lambda tv: abs(tv[0] - x))
        return best[1]
    for k in range(-1, 40):
        x = k * 0.1
        print("%6.2f  %7.1f   %9.1f  %13.1f  %9.1f  %12.1f" % (x, at(pp, x), at(fr, x), interp(st, sf, x), at(rr, x), interp(st, sr, x)))
    W, H = 64, 16
    pmax = max(max(v for _, v in fr), max(v for _, v in rr), 1.0)
    grid = [[" "] * W for _ in range(H)]
    tspan = 4.0
    for x, v in fr:
        if 0 <= x < tspan:
            grid[H - 1 - min(H - 1, int(v / pmax * (H - 1) + 0.5))][int(x / tspan * W)] = "F"
    for x, v in rr:
        if 0 <= x < tspan:
            c = int(x / tspan * W)
            r = H - 1 - min(H - 1, int(v / pmax * (H - 1) + 0.5))
            grid[r][c] = "*" if grid[r][c] in ("F", "*") else "R"
    yt = H - 1 - int(thr / pmax * (H - 1) + 0.5)
    for c in range(W):
        if grid[yt][c] == " ":
            grid[yt][c] = "-"
    print()
    print("F front, R rear, * both; ---- 75 %% of cut-in (%.0f kPa); x: 0..%.0f s" % (thr, tspan))
    for i, row in enumerate(grid):
        lab = pmax * (H - 1 - i) / (H - 1)
        print("%6.0f |%s" % (lab, "".join(row)))
    print("       +" + "-" * W)
    print("        0" + " " * (W // 2 - 2) + "%.0f" % (tspan / 2) + " " * (W // 2 - 2) + "%.0f s" % tspan)
    print()
    print("Response time (pedal onset to 75 % of cut-in, UNECE R13 limit 0.6 s; R13 rounds to 0.1 s):")
    for key, what in (("profile", "onset = the pedal profile's start on the bus; offline model of the profile"),
                      ("received", "onset = the first pedal frame > 0 % on the bus; offline model of the frames as received")):
        print("  %s:" % what)
        for name in ("front", "rear"):
            if (key, name) in res:
                rb, rs = res[(key, name)]
                r13 = round(rb + 1e-9, 1)
                print("    %-5s bench %.3f s (rounded %.1f s: R13 %s)   offline %.3f s   difference %+.1f ms"
                      % (name, rb, r13, "pass" if r13 <= 0.6 else "fail, over 0.6 s", rs, (rb - rs) * 1e3))


def check_timeout(run, tools, out, plot):
    tmo = 0.100  # scenarios/timeout.sh: --input-timeout-ms 100
    t_stopmark = run.mark_time("frames_stopped")
    t_backmark = run.mark_time("frames_back")
    if not common(run, 1, tmo, (t_stopmark, t_backmark)):
        return
    pedal = [(t, p) for t, p in run.pedal_rx()]
    t_last = max(t for t, _ in pedal if t < t_stopmark)
    t_back = min(t for t, _ in pedal if t > t_backmark)
    status = run.series(ST, "Status_InputTimeout")
    src = run.series(ST, "Status_PedalSource")
    front = run.series(P1, "ChamberPressFront")
    lat = run.stats["latency"]["p999_us"] * 1e-6
    t_first = pedal[0][0]
    # no timeout while frames flow (from 2 status periods after the first frame)
    flowing = [v for t, v in status if t_first + 2 * STATUS_PERIOD_S < t < t_last]
    ok(flowing and max(flowing) == 0, "timeout: InputTimeout 0 in all %d status frames while pedal frames flow" % len(flowing),
       timing=run.name in unbounded)
    first_on = next((t for t, v in status if t > t_last and v == 1), None)
    if ok(first_on is not None, "timeout: status reports InputTimeout after the pedal frames stop"):
        d = first_on - t_last
        hi = tmo + STATUS_PERIOD_S + lat + 0.001
        fig("timeout.reported_after_ms", round(d * 1e3, 1))
        ok(tmo - 0.002 <= d <= hi, "timeout: reported %.1f ms after the last frame (configured %.0f ms; allowed %.0f..%.1f ms = timeout + status period %.0f ms + wake-up p99.9 %.1f ms)"
           % (d * 1e3, tmo * 1e3, (tmo - 0.002) * 1e3, hi * 1e3, STATUS_PERIOD_S * 1e3, lat * 1e3))
    during = [v for t, v in status if t_last + tmo + STATUS_PERIOD_S + lat + 0.002 < t < t_back]
    ok(during and min(during) == 1, "timeout: InputTimeout stays 1 in all %d status frames without pedal frames" % len(during))
    srcd = [v for t, v in src if t_last + tmo + STATUS_PERIOD_S + lat + 0.002 < t < t_back]
    ok(srcd and max(srcd) == 0, "timeout: PedalSource 0 (none) while timed out")
    held = mean_between(front, t_last - 0.5, t_last)
    low = mean_between(front, t_back - 0.1, t_back)
    fig("timeout.front_held_kpa", round(held, 1))
    fig("timeout.front_failsafe_kpa", round(low, 1))
    # released: under 10 % of the held pressure 0.9 s in (the delivery lines vent the chambers in about a second)
    ok(held > 300 and low < 0.1 * held, "timeout: fail-safe release: front %.1f kPa held, %.1f kPa 0.9 s into the timeout" % (held, low))
    first_off = next((t for t, v in status if t > t_back and v == 0), None)
    if ok(first_off is not None, "timeout: InputTimeout clears when frames come back"):
        d = first_off - t_back
        hi = STATUS_PERIOD_S + lat + 0.002
        fig("timeout.cleared_after_ms", round(d * 1e3, 1))
        ok(d <= hi, "timeout: cleared %.1f ms after the first frame back (allowed %.1f ms = status period + wake-up p99.9 + 2 ms)" % (d * 1e3, hi * 1e3))
    srcb = [v for t, v in src if t_back + 0.05 < t < t_back + 1.4]
    ok(srcb and min(srcb) == 1 and max(srcb) == 1, "timeout: PedalSource 1 (HIL_PedalCmd) again after frames are back")
    again = mean_between(front, t_back + 1.0, t_back + 1.4)
    ok(abs(again - held) <= 2 * TOL_P_KPA, "timeout: front back to %.1f kPa (held %.1f kPa before the timeout)" % (again, held))


def check_badtraffic(run, tools, out, plot):
    if not common(run, 0):
        return
    s = run.stats
    sent = {}
    with open(os.path.join(run.d, "sent")) as f:
        for line in f:
            k, v = line.split()
            sent[k] = int(v)
    ok(run.rc.get("cangen") == [["0"]], "badtraffic: cangen flood ran (exit %s)" % run.rc.get("cangen"))
    pedal_sent = sum(1 for l in open(os.path.join(out, "steady.log")) if l.startswith("("))
    marks = run.markers_seen_by_node()
    # flood protection (rt.h, rt_node_input_filters): the node's IDs on their own socket, the
    # rest on a counting one, whose kernel queue is what a flood overflows
    in_drops, drops = s["transport_kernel_drops"], s["transport_kernel_drops"] + s.get("monitor_kernel_drops", 0)
    print("  sent: %s; %d pedal frames, %d marker frames seen; kernel receive-queue drops %d (input socket %d, "
          "counting socket %d)" % (", ".join("%s %d" % kv for kv in sent.items()), pedal_sent, marks, drops, in_drops,
                                   s.get("monitor_kernel_drops", 0)))
    fig("badtraffic.kernel_drops", drops)
    fig("badtraffic.input_socket_drops", in_drops)
    for kind, key in (("dlc", "rx_dlc_errors"), ("rtr", "rx_rtr"), ("range", "rx_range_errors"),
                      ("checksum", "rx_checksum_errors"), ("fd", "transport_fd_rejected"), ("err", "rx_err_frames")):
        ok(s[key] == sent[kind], "badtraffic: %s = %d, %d sent" % (key, s[key], sent[kind]))
    exp_unknown = sent["unknown"] + sent["flood"] + marks
    got = s["rx_unknown_id"]
    lost_pedal = pedal_sent - s["rx_accepted"]
    ok(got <= exp_unknown and got + drops == exp_unknown + lost_pedal,
       "badtraffic: rx_unknown_id %d + kernel drops %d = %d unknown + %d flood + %d markers + %d pedal frames lost"
       % (got, drops, sent["unknown"], sent["flood"], marks, lost_pedal))
    ok(lost_pedal == 0 and in_drops == 0,
       "badtraffic: %d of %d pedal frames accepted in the flood: %d lost (input socket kernel drops %d)"
       % (s["rx_accepted"], pedal_sent, lost_pedal, in_drops))
    ok((lost_pedal == 0 and s["counter_errors"] == 0) or 1 <= s["counter_errors"] <= lost_pedal,
       "badtraffic: counter errors %d for %d lost pedal frames (a run of lost frames is one error)" % (s["counter_errors"], lost_pedal))
    # outputs stay correct: front/rear during the bad traffic and the flood against the offline model at 50 %
    # reference: the model on the pedal as the node received it (the flood
    # delays canplayer by up to ~0.1 s under emulation; the value is the
    # same 50 %, the schedule is not)
    pedal = run.pedal_rx()
    t_on = onset(pedal)
    rcsv = os.path.join(out, "steady.received.csv")
    staircase_csv(pedal, t_on, rcsv)
    st, sf, sr, _ = tools.sim(rcsv, os.path.join(out, "steady.sim.csv"), pedal[-1][0] - t_on + 0.5)
    tol, _ = tol_time(run, t_on, pedal, received=True)
    t_b, t_fe = run.mark_time("bad_start"), run.mark_time("flood_end")
    for name, sig, sv in (("front", "ChamberPressFront", sf), ("rear", "ChamberPressRear", sr)):
        ser = [(t, v) for t, v in run.series(P1, sig) if t_b <= t <= t_fe]
        compare_curve("badtraffic: %s during bad traffic and flood" % name, ser, t_on, st, sv, tol, 30)
    # period
    tx = [t for t, fid, _, _, dr in run.raw if dr == "T" and fid == 0x0CFF2080]
    t_fs = run.mark_time("flood_start")
    quiet = intervals([t for t in tx if t_on < t < t_b])
    flood = intervals([t for t in tx if t_fs <= t <= t_fe])
    print("  HIL_Pressures1 intervals: quiet p50 %.2f / p99 %.2f / max %.2f ms (n %d); flood (%.2f s) p50 %.2f / p99 %.2f / max %.2f ms (n %d)"
          % (quiet["p50_ms"], quiet["p99_ms"], quiet["max_ms"], quiet["n"], t_fe - t_fs,
             flood.get("p50_ms", 0), flood.get("p99_ms", 0), flood.get("max_ms", 0), flood["n"]))
    fig("badtraffic.flood_s", round(t_fe - t_fs, 2))
    fig("badtraffic.flood_rate_fps", round(sent["flood"] / max(t_fe - t_fs, 1e-6)))
    fig("badtraffic.p1_interval_flood_p50_ms", round(flood.get("p50_ms", 0), 2))
    fig("badtraffic.p1_interval_flood_max_ms", round(flood.get("max_ms", 0), 2))
    fig("badtraffic.p1_interval_quiet_p50_ms", round(quiet.get("p50_ms", 0), 2))
    fig("badtraffic.p1_interval_flood_p99_ms", round(flood.get("p99_ms", 0), 2))
    goal = flood["n"] > 0 and flood["p99_ms"] <= 6.0
    print("  goal: HIL_Pressures1 every 5 ms during the flood (p99 <= 6 ms): %s" % ("met" if goal else "NOT met on this machine"))
    # What the node must do whatever the machine: never leave a due output
    # unsent longer than its own measured lateness explains (5 ms + the
    # longest wake-up latency + the longest cycle compute time).
    lim = 5.0 + s["latency"]["max_us"] / 1e3 + s["compute"]["max_us"] / 1e3
    ok(flood["n"] > 0 and flood["max_ms"] <= lim,
       "badtraffic: longest HIL_Pressures1 gap in the flood %.1f ms <= 5 ms + wake-up max + compute max = %.1f ms"
       % (flood.get("max_ms", 0), lim))
    span = tx[-1] - tx[0]
    expected = span / OUT_PERIOD_S + 1
    fig("badtraffic.p1_frames_pct", round(100.0 * len(tx) / expected, 1))
    print("  %d HIL_Pressures1 frames in %.2f s: %.1f %% of one per 5 ms (a late cycle sends each due message once)"
          % (len(tx), span, 100.0 * len(tx) / expected))


def check_replay(run, tools, out, plot):
    if not common(run, 0):
        return
    pedal = run.pedal_rx()
    t_on = onset(pedal)
    inlog = os.path.join(out, "replay.log")
    for label, src in (("the pedal log canplayer played", inlog), ("the frames the node received (its record)", run.hil_log)):
        tol, t0 = tol_time(run, t_on, pedal, received=(src != inlog))
        off = os.path.join(out, "replay.offline.%s.log" % ("log" if src == inlog else "record"))
        tools.run("replay", "--in", src, "--out", off, "--tail", "0.5", "--input-timeout-ms", "500")  # as scenarios/replay.sh
        rows = tools.decode(off)
        # onset of the offline run: the first pressed pedal frame of its input
        in_rows = tools.decode(src)
        o_on = onset([(t, v["PedalTravel"]) for t, m, v in in_rows if m == "HIL_PedalCmd" and "PedalTravel" in v])
        for sig in ("ChamberPressFront", "ChamberPressRear"):
            ref = [(t - o_on, v[sig]) for t, m, v in rows if m == P1 and sig in v]
            rt = [a for a, _ in ref]
            rv = [b for _, b in ref]
            compare_curve("replay: %s, bench vs airbrake replay of %s" % (sig, label), run.series(P1, sig), t0, rt, rv, tol, 3.3,
                          TOL_P_CURVE_KPA)


def check_shutdown(run, tools, out, plot):
    if not common(run, 0):
        return
    s = run.stats
    t_term, t_exit = run.mark_time("hil_sigterm"), run.mark_time("hil_exited")
    # The marks are cansend processes (about 0.1 s each under emulation), so
    # these are upper bounds: sigterm mark -> kill -> exit -> exited mark.
    hil_ids0 = HIL_TX_IDS
    last = max(t for t, fid, _, _, _ in run.bus if fid in hil_ids0)
    fig("shutdown.sigterm_mark_to_last_frame_ms", round((last - t_term) * 1e3, 1))
    fig("shutdown.sigterm_mark_to_exited_mark_ms", round((t_exit - t_term) * 1e3, 1))
    ok(0 < last - t_term < 0.3, "shutdown: last frame from the node %.1f ms after the SIGTERM mark (< 300 ms)" % ((last - t_term) * 1e3))
    ok(t_exit - t_term < 1.0, "shutdown: exit reaped %.1f ms after the SIGTERM mark (< 1 s; includes two cansend processes)" % ((t_exit - t_term) * 1e3))
    err = open(os.path.join(run.d, "hil.err")).read()
    ok("cycles of" in err and "record:" in err, "shutdown: final statistics printed on stderr")
    lines = open(run.hil_log).read().split("\n")
    ok(lines[-1] == "" and len(lines) - 1 == len(run.raw), "shutdown: every record line complete (%d lines, last ends in newline)" % len(run.raw))
    nT = sum(1 for r in run.raw if r[4] == "T")
    nR = sum(1 for r in run.raw if r[4] == "R")
    ok(nT == s["tx_frames"] and nR == s["rx_frames"] and len(run.raw) == s["record_written"],
       "shutdown: record has %d sent = tx_frames %d, %d received = rx_frames %d" % (nT, s["tx_frames"], nR, s["rx_frames"]))
    hil_ids = HIL_TX_IDS
    busT = [(fid, d) for t, fid, d, _, _ in run.bus if fid in hil_ids and t < t_exit]
    recT = [(fid, d) for _, fid, d, _, dr in run.raw if dr == "T"]
    ok(busT and recT and busT == recT[-len(busT):],
       "shutdown: the node's last %d frames on the bus (candump) equal the record's last %d, in order" % (len(busT), len(busT)))
    after = [1 for t, fid, _, _, _ in run.bus if fid in hil_ids and t > t_exit]
    ok(not after, "shutdown: no frame from the node after it exited")


def status_rows(run, t_from=None, t_to=None):
    return [(t, v) for t, m, v in run.rows if m == ST and (t_from is None or t >= t_from) and (t_to is None or t <= t_to)]


def check_monitor(run, tools, out, plot):
    if not common(run, 1):   # the 1 s freeze is longer than the 500 ms timeout: one timeout
        return
    s = run.stats
    # the freeze as the node received it: the first pedal frame repeating its predecessor's counter .. the last
    prev, frozen = None, []
    for t, fid, d, kind, dr in run.raw:
        if fid != PEDAL_ID or dr != "R" or kind != "can" or len(d) != 16:
            continue
        c = int(d[8:10], 16) & 0x0F
        if prev is not None and c == prev:
            frozen.append(t)
        prev = c
    ok(len(frozen) == 99, "monitor: %d frames with a frozen counter received (99 in the log)" % len(frozen))
    if not frozen:
        return
    t_f0, t_f1 = frozen[0], frozen[-1]
    ok(s["rx_counter_repeated"] == 1 and s["rx_counter_repeated"] + s["rx_counter_stuck"] == len(frozen),
       "monitor: counter repeated %d + stuck %d = %d frozen frames" % (s["rx_counter_repeated"], s["rx_counter_stuck"], len(frozen)))
    ok(s["input_invalid_episodes"] == 1, "monitor: the source was disqualified once (%d)" % s["input_invalid_episodes"])
    sent = dict(l.split() for l in open(os.path.join(run.d, "sent")))
    ok(s["rx_impostor"] == int(sent["impostor"]), "monitor: rx_impostor %d, %s sent" % (s["rx_impostor"], sent["impostor"]))
    # on the bus: every status frame from 0.1 s into the freeze to its end says fail-safe and input invalid
    st = status_rows(run, t_f0 + 0.1, t_f1)
    bad = [(t, v) for t, v in st if not (v["Status_FailSafe"] == 1 and v["Status_InputInvalid"] == 1)]
    ok(len(st) >= 30 and not bad, "monitor: %d status frames in the freeze say FailSafe and InputInvalid (%d do not)"
       % (len(st), len(bad)))
    # every frozen frame's counter error reaches the bus: a status frame with bit 0 within 0.1 s after it
    # (the latch holds it until the next status frame; the node may read the frame a late cycle later)
    flagged = [t for t, v in status_rows(run, t_f0, t_f1 + 0.2) if int(v["Status_InputErrors"]) & 1]
    missed = [t for t in frozen if not any(t <= u <= t + 0.1 for u in flagged)]
    ok(not missed, "monitor: every frozen frame's counter error is in a status frame (InputErrors bit 0) within 0.1 s "
       "(%d are not)" % len(missed))
    t_i0, t_i1 = run.mark_time("impostor_start"), run.mark_time("impostor_end")
    imp = [t for t, v in status_rows(run, t_i0, t_i1 + 0.05) if int(v["Status_InputErrors"]) & 32]
    ok(imp, "monitor: a status frame in the impostor's window has InputErrors bit 5 (%d)" % len(imp))
    # the node's own frames only (" T"): the impostor's 1638.4 kPa frames are in the record as " R"
    front = [(t, int(d[2:4] + d[0:2], 16) * 0.025) for t, fid, d, kind, dr in run.raw
             if dr == "T" and fid == 0x0CFF2080 and kind == "can" and len(d) == 16]
    end_freeze = [v for t, v in front if t_f1 - 0.1 <= t <= t_f1]
    after = [v for t, v in front if t_f1 + 0.8 <= t <= t_f1 + 0.9]
    before = [v for t, v in front if t_f0 - 0.1 <= t <= t_f0]
    # released: under 15 % of the pressure before the freeze by its end (the delivery lines vent the
    # chambers in about a second) (the release's tail; the freeze as
    # received may be shorter than 1 s when canplayer is starved: timing)
    ok(end_freeze and before and max(end_freeze) < 0.15 * min(before),
       "monitor: released in the freeze (front %.1f kPa at its end, < 15 %% of %.1f kPa before it)"
       % (max(end_freeze) if end_freeze else -1, min(before) if before else -1), timing=True)
    ok(after and min(after) > 200.0, "monitor: brakes again after it (front %.1f kPa 0.8 s later, > 200)"
       % (min(after) if after else -1))
    fig("monitor.status_frames_in_freeze", len(st))


FAULTCMD_ID = 0x18FF11F9  # HIL_FaultCmd (dbc/airbrake.dbc)


def check_faultcmd(run, tools, out, plot):
    """scenarios/faultcmd.sh: loss of the front circuit switched on and off by HIL_FaultCmd, then the
    front delivery line blocked (id 15) before the release."""
    if not common(run, 0):
        return
    s = run.stats
    ok(s["cmd_accepted"] == 3 and s["cmd_refused"] == 0 and s["cmd_rejected"] == 0,
       "faultcmd: 3 commands accepted, none refused or rejected (%d, %d, %d)"
       % (s["cmd_accepted"], s["cmd_refused"], s["cmd_rejected"]))
    cmds = [t for t, fid, d, kind, dr in run.raw if fid == FAULTCMD_ID and dr == "R" and kind == "can"]
    ok(len(cmds) == 3, "faultcmd: the node received 3 HIL_FaultCmd frames (%d)" % len(cmds))
    if len(cmds) != 3:
        return
    t_on, t_off, t_blk = cmds
    acks = run.series("HIL_FaultStatus", "FaultStatus_ActiveMask")
    rows = [(t, v) for t, m, v in run.rows if m == "HIL_FaultStatus"]
    def first_after(t0):
        return next(((t, v) for t, v in rows if t >= t0), (None, None))
    ta, va = first_after(t_on)
    ok(ta is not None and ta - t_on < 0.1 and va["FaultStatus_LastResult"] == 1 and va["FaultStatus_ActiveMask"] == 1
       and va["FaultStatus_ActiveCount"] == 1 and va["FaultStatus_LastId"] == 1 and va["FaultStatus_LastCmdSeq"] == 0,
       "faultcmd: the on command acknowledged %.1f ms after it: accepted, loss (bit 0) active, 1 fault, counter 0 (%s)"
       % ((ta - t_on) * 1e3 if ta else -1, va))
    tb, vb = first_after(t_off)
    ok(tb is not None and tb - t_off < 0.1 and vb["FaultStatus_LastResult"] == 1 and vb["FaultStatus_ActiveMask"] == 0
       and vb["FaultStatus_ActiveCount"] == 0 and vb["FaultStatus_LastCmdSeq"] == 1,
       "faultcmd: the off command acknowledged %.1f ms after it: accepted, nothing active, counter 1 (%s)"
       % ((tb - t_off) * 1e3 if tb else -1, vb))
    held = [v for t, v in acks if ta is not None and ta <= t < t_off]
    ok(held and all(v == 1 for v in held), "faultcmd: every HIL_FaultStatus between the commands says loss active (%d)"
       % len(held))
    st = [v["Status_FaultsActive"] for t, v in status_rows(run, t_on + 0.05, t_off)]
    ok(st and all(v == 1 for v in st), "faultcmd: HIL_Status says 1 fault active between the commands (%d frames)"
       % len(st))
    front = run.series("HIL_Pressures1", "ChamberPressFront")
    rear = run.series("HIL_Pressures1", "ChamberPressRear")
    f0, r0 = mean_between(front, t_on - 0.2, t_on), mean_between(rear, t_on - 0.2, t_on)
    f1, r1 = mean_between(front, t_off - 0.3, t_off), mean_between(rear, t_off - 0.3, t_off)
    f2 = mean_between(front, t_off + 0.8, t_off + 1.2)
    ok(f0 > 400 and f1 < 0.15 * f0, "faultcmd: the front circuit lost: %.1f kPa before, %.1f at the end of the loss" % (f0, f1))
    ok(r0 > 400 and abs(r1 - r0) < 0.05 * r0, "faultcmd: the rear circuit keeps braking: %.1f kPa before, %.1f at the "
       "end of the loss" % (r0, r1))
    ok(f2 > 200, "faultcmd: the front brakes again after the off: %.1f kPa 0.8-1.2 s later" % f2)
    # the front line blocked (id 15, bit 14) while braking; the release after the log empties the rear only
    tc, vc = first_after(t_blk)
    ok(tc is not None and tc - t_blk < 0.1 and vc["FaultStatus_LastResult"] == 1
       and vc["FaultStatus_ActiveMask"] == 1 << 14 and vc["FaultStatus_LastId"] == 15 and vc["FaultStatus_LastCmdSeq"] == 2,
       "faultcmd: the block command acknowledged %.1f ms after it: accepted, restrict (bit 14) active, counter 2 (%s)"
       % ((tc - t_blk) * 1e3 if tc else -1, vc))
    f3, r3 = mean_between(front, t_blk - 0.2, t_blk), mean_between(rear, t_blk - 0.2, t_blk)
    t_end = front[-1][0] if front else t_blk
    f4, r4 = mean_between(front, t_end - 0.3, t_end), mean_between(rear, t_end - 0.3, t_end)
    tmo = [t for t, v in status_rows(run, t_blk) if v["Status_InputTimeout"] == 1]
    ok(tmo and t_end - tmo[0] > 0.5, "faultcmd: the pedal timed out %.2f s before the record's end (fail-safe release)"
       % ((t_end - tmo[0]) if tmo else -1))
    ok(r3 > 400 and r4 < 50, "faultcmd: the rear chambers empty after the release: %.1f -> %.1f kPa" % (r3, r4))
    ok(f3 > 200 and abs(f4 - f3) < 0.05 * f3, "faultcmd: the blocked front chambers keep their pressure through the "
       "release: %.1f -> %.1f kPa" % (f3, f4))
    fig("faultcmd.block_front_kpa", [round(f3, 1), round(f4, 1)])
    fig("faultcmd.block_rear_kpa", [round(r3, 1), round(r4, 1)])
    fig("faultcmd.ack_on_ms", round((ta - t_on) * 1e3, 1) if ta else None)
    fig("faultcmd.front_kpa", [round(f0, 1), round(f1, 1), round(f2, 1)])
    fig("faultcmd.rear_kpa", [round(r0, 1), round(r1, 1)])


def check_faultfile(run, tools, out, plot):
    """scenarios/faultfile.sh: loss of the front circuit at 2.5 s and a stuck port-21 sensor at
    4.0 s of model time, from the node's --scenario file."""
    if not common(run, 0):
        return
    # model time 0: the node's first HIL_Pressures1 (sent every 5 ms from its first cycle)
    t0 = next((t for t, m, v in run.rows if m == "HIL_Pressures1"), None)
    rows = [(t, v) for t, m, v in run.rows if m == "HIL_FaultStatus"]
    def first_with(bit):
        return next((t for t, v in rows if int(v["FaultStatus_ActiveMask"]) >> bit & 1), None)
    t_loss, t_stuck = first_with(0), first_with(4)
    ok(t_loss is not None and t0 is not None and 2.4 <= t_loss - t0 <= 2.8,
       "faultfile: HIL_FaultStatus shows the loss (bit 0) %.3f s after the node started (scenario: 2.5 s)"
       % ((t_loss - t0) if t_loss and t0 is not None else -1))
    ok(t_stuck is not None and t0 is not None and 3.9 <= t_stuck - t0 <= 4.3,
       "faultfile: HIL_FaultStatus shows the stuck sensor (bit 4) %.3f s after the node started (scenario: 4.0 s)"
       % ((t_stuck - t0) if t_stuck and t0 is not None else -1))
    if t_loss is None or t_stuck is None:
        return
    st1 = [v["Status_FaultsActive"] for t, v in status_rows(run, t_loss + 0.05, t_stuck - 0.05)]
    st2 = [v["Status_FaultsActive"] for t, v in status_rows(run, t_stuck + 0.05)]
    ok(st1 and all(v == 1 for v in st1) and st2 and all(v == 2 for v in st2),
       "faultfile: HIL_Status counts 1 fault after the loss (%d frames), 2 after the stuck sensor (%d frames)"
       % (len(st1), len(st2)))
    front = run.series("HIL_Pressures1", "ChamberPressFront")
    rear = run.series("HIL_Pressures1", "ChamberPressRear")
    p21 = run.series("HIL_Pressures1", "FBVDeliveryPress21")
    f0, r0 = mean_between(front, t_loss - 0.3, t_loss), mean_between(rear, t_loss - 0.3, t_loss)
    f1, r1 = mean_between(front, t_stuck - 0.3, t_stuck), mean_between(rear, t_stuck - 0.3, t_stuck)
    ok(f0 > 400 and f1 < 0.15 * f0, "faultfile: the front circuit lost: %.1f kPa before, %.1f 1.2-1.5 s later" % (f0, f1))
    ok(r0 > 400 and abs(r1 - r0) < 0.05 * r0, "faultfile: the rear circuit keeps braking: %.1f kPa before, %.1f "
       "1.2-1.5 s later" % (r0, r1))
    held = [v for t, v in p21 if t > t_stuck + 0.02]
    r_end = [v for t, v in rear if t > rear[-1][0] - 0.3] if rear else []   # the record's last 0.3 s
    ok(held and max(held) - min(held) < 1e-6 and held[0] > 400,
       "faultfile: FBVDeliveryPress21 holds %.3f kPa from the stuck fault to the end (%d frames, spread %.3f kPa)"
       % (held[0] if held else -1, len(held), (max(held) - min(held)) if held else -1))
    ok(r_end and max(r_end) < 50, "faultfile: the rear chambers emptied after the release (%.1f kPa at the end) while "
       "port 21 reads %.1f kPa" % (max(r_end) if r_end else -1, held[-1] if held else -1))
    fig("faultfile.loss_s", round(t_loss - t0, 3) if t0 is not None else None)
    fig("faultfile.stuck_s", round(t_stuck - t0, 3) if t0 is not None else None)
    fig("faultfile.front_kpa", [round(f0, 1), round(f1, 1)])
    fig("faultfile.rear_kpa", [round(r0, 1), round(r1, 1)])


def check_stall(run, tools, out, plot):
    if not common(run, 0, tmo_s=1.0):
        return
    s = run.stats
    t_stop, t_cont = run.mark_time("sigstop"), run.mark_time("sigcont")
    print("  stall: overruns %d, missed periods %d, longest %d us, caught up %d us, dropped %d us, watchdog trips %d"
          % (s["overruns"], s["missed_ticks"], s["late_max_us"], s["caught_up_us"], s["dropped_model_us"], s["watchdog_trips"]))
    fig("stall.late_max_ms", s["late_max_us"] / 1e3)
    ok(s["late_max_us"] >= 400000, "stall: the longest late cycle missed %.0f ms (the stop was 0.5 s)" % (s["late_max_us"] / 1e3))
    ok(s["caught_up_us"] >= s["late_max_us"] and s["dropped_model_us"] == 0,
       "stall: the missed time was caught up (%d us caught up, %d dropped)" % (s["caught_up_us"], s["dropped_model_us"]))
    ok(s["watchdog_trips"] >= 1, "stall: the watchdog tripped (%d)" % s["watchdog_trips"])
    st = status_rows(run, t_stop)
    late = [v for t, v in st if v["Status_LateCycle"] == 1 and v["Status_Watchdog"] == 1]
    ok(late, "stall: a status frame after the stop has LateCycle and Watchdog")
    last = st[-1][1]["Status_OverrunCount"] if st else -1
    ok(st and s["late_max_us"] / 1e3 - 1 <= last <= s["missed_ticks"],
       "stall: Status_OverrunCount %d counts missed periods (stats %d; the stall alone %d)" % (last, s["missed_ticks"], s["late_max_us"] // 1000))
    err = [t for t, fid, d, _, dr in run.raw if dr == "T" and fid == 0x0CFF2080 and d.upper() == "00FE00FE00FE00FE"]
    # (an emulator stall of 100 ms or more trips it too: those are right as well)
    ok(any(t >= t_stop for t in err), "stall: a HIL_Pressures1 frame with J1939 error values (0xFE00) after the stall "
       "(%d in the run)" % len(err))


def check_kill9(run, tools, out, plot):
    ok(run.rc.get("hil_killed") == [["137"]], "kill9: the node died of SIGKILL (exit %s)" % run.rc.get("hil_killed"))
    text = open(run.hil_log).read()
    lines = text.split("\n")
    ok(lines[-1] == "" and len(lines) - 1 == len(run.raw),
       "kill9: every record line whole (%d lines, %d frames; the last ends in a newline)" % (len(lines) - 1, len(run.raw)))
    ok(len(run.rows) == len([r for r in run.raw if r[1] != MARK_ID]), "kill9: dbc decode reads every frame of the record (%d rows)" % len(run.rows))
    tools.run("replay", "--in", run.hil_log, "--out", os.path.join(out, "kill9.replay.log"))
    t_kill = run.mark_time("kill9")
    hil_ids = HIL_TX_IDS
    bus_old = [(fid, d) for t, fid, d, _, _ in run.bus if fid in hil_ids and t < t_kill - 0.05]
    recT = [(fid, d) for _, fid, d, _, dr in run.raw if dr == "T"]
    # candump starts after the node: the bus has a tail of the record's frames
    start = next((i for i in range(len(recT) - len(bus_old) + 1) if recT[i:i + len(bus_old)] == bus_old), -1) if bus_old else -1
    ok(start >= 0, "kill9: the node's %d frames on the bus until 50 ms before the kill are all in the record, in order "
       "(record has %d)" % (len(bus_old), len(recT)))
    bus_all = [t for t, fid, _, _, _ in run.bus if fid in hil_ids]
    in_rec = len(recT) - max(start, 0)   # the record's frames from the bus's first one on
    lost = len(bus_all) - in_rec
    span = (bus_all[-1] - bus_all[in_rec]) * 1e3 if 0 <= in_rec < len(bus_all) else 0.0
    fig("kill9.lost_frames", lost)
    fig("kill9.lost_window_ms", round(span, 1))
    print("  kill9: %d of the node's frames on the bus are not in the record (the last %.1f ms)" % (lost, span))


def check_socketcan(run, tools, out, plot):
    rc = run.rc.get("test_socketcan_vcan")
    txt = open(os.path.join(run.d, "test.out")).read()
    m = re.search(r"\[  PASSED  \] (\d+) test", txt)
    ok(rc == [["0"]] and m is not None and "SKIPPED" not in txt,
       "socketcan: test_socketcan_vcan passed on real vcan (exit %s, %s tests passed)" % (rc, m.group(1) if m else 0))


XBR_ID = (3 << 26) | (0x04 << 16) | (0x0B << 8) | 0x2A   # bench/xbr.py
EBC5_PERIOD_S = 0.100
XBR_TIMEOUT_S = 0.500   # scenarios/xbr.sh: --xbr-timeout-ms 500
XBR_SETTLE_S = 0.5      # stated: within +-0.3 m/s^2 this long after the first XBR frame (test_rt_vehicle: 0.128 s)


def check_xbr(run, tools, out, plot):
    """ECU in the loop: decoded through dbc/airbrake_ecu.dbc (the node's own
    record), the deceleration reaches -3 +- 0.3 m/s^2 and stays, EBC1/EBC5
    say who controls; a wrong checksum and the timeout release XBR control
    and EBC5 says so."""
    if not common(run, 0):
        return
    ecu = os.path.join(os.path.dirname(tools.dbc), "airbrake_ecu.dbc")
    rows = tools.decode(run.hil_log, ecu)
    ser = lambda msg, sig: [(t, v[sig]) for t, m, v in rows if m == msg and sig in v]
    acc = ser("HIL_Vehicle", "VehicleAccel")
    mode = ser("EBC5", "XBRActiveControlMode")
    state = ser("EBC5", "XBRSystemState")
    sa = ser("EBC1", "SrcAddrCtrlDevBrakeCtrl")
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    import xbr as acc_ecu  # bench/xbr.py: its checksum tells the bad frames
    rx = [(t, acc_ecu.checksum_ok(bytes.fromhex(d))) for t, fid, d, kind, dr in run.raw
          if fid == XBR_ID and dr == "R" and len(d) == 16]
    xbr = [t for t, _ in rx]
    t_stop = run.mark_time("xbr_stopped")
    if not ok(len(xbr) >= 270, "xbr: the node received %d XBR frames (the ACC sent 275 at 20 ms)" % len(xbr)):
        return
    t0 = xbr[0]
    bad_first = min(t for t, good in rx if not good)
    good_first = min(t for t, good in rx if good and t > bad_first)
    last = max(t for t in xbr if t < t_stop + 0.1)
    # a gap in the ACC's own frames (canplayer starved by the machine) within the
    # node's wake-up max of the timeout makes a release legitimate: the checks
    # of XBR control then end at the gap, and the run's timing is unbounded
    margin = run.stats["latency"]["max_us"] * 1e-6 + 0.001
    gaps = [(b - a, a) for a, b in zip(xbr, xbr[1:])
            if (b <= bad_first or a >= good_first) and b - a >= XBR_TIMEOUT_S - margin]
    fig("xbr.acc_gap_max_ms", round(max([b - a for a, b in zip(xbr, xbr[1:]) if b < t_stop + 0.1] or [0]) * 1e3, 1))
    if gaps:
        unbounded.add(run.name)
        print("  note: the ACC's frames had a %.0f ms gap at %.2f s (XBR timeout %.0f ms): a release there is the node doing its job"
              % (gaps[0][0] * 1e3, gaps[0][1] - t0, XBR_TIMEOUT_S * 1e3))
    end1 = min([a for _, a in gaps if a < bad_first] + [bad_first])
    t_in = next((t for t, a in acc if t > t0 and abs(a + 3.0) <= 0.3), None)
    if ok(t_in is not None, "xbr: the deceleration reaches -3 +- 0.3 m/s^2"):
        fig("xbr.within_0.3_after_ms", round((t_in - t0) * 1e3, 1))
        ok(t_in - t0 <= XBR_SETTLE_S, "xbr: within +-0.3 m/s^2 %.0f ms after the first XBR frame (stated %.0f ms; HIL_Vehicle every 50 ms)"
           % ((t_in - t0) * 1e3, XBR_SETTLE_S * 1e3), timing=True)
        held = [a for t, a in acc if t_in <= t < end1]
        worst = max(abs(a + 3.0) for a in held)
        fig("xbr.largest_error_m_s2", round(worst, 3))
        ok(worst <= 0.3, "xbr: stays within +-0.3 m/s^2 until the bad checksums (largest error %.3f in %d frames)" % (worst, len(held)))
    m_on = [v for t, v in mode if t_in and t_in < t < end1]
    ok(m_on and min(m_on) == 3 == max(m_on), "xbr: EBC5 XBR active control mode 3 (maximum) while XBR controls")
    s_on = [v for t, v in sa if t_in and t_in < t < end1]
    ok(s_on and min(s_on) == 0x2A == max(s_on), "xbr: EBC1 source address of the controlling device 0x2A (the ACC)")
    before = [v for t, v in mode if t < bad_first]
    ok(before and before[-1] == 3, "xbr: XBR in control (EBC5 mode 3) in the last EBC5 before the bad checksums",
       timing=end1 < bad_first)
    rel = next((t for t, v in mode if t > bad_first and v == 0), None)
    st2 = next((t for t, v in state if t > bad_first and v == 2), None)
    lat = run.stats["latency"]["p999_us"] * 1e-6
    hi = 2 * 0.020 + EBC5_PERIOD_S + lat + 0.02   # the 3rd bad frame disqualifies, then the next EBC5
    if ok(rel is not None and st2 is not None, "xbr: EBC5 says released after the wrong checksums (mode 0, state 2)"):
        fig("xbr.checksum_release_reported_ms", round((rel - bad_first) * 1e3, 1))
        ok(rel - bad_first <= hi and st2 - bad_first <= hi,
           "xbr: reported %.0f ms after the first bad frame (allowed %.0f ms: 3 frames + EBC5 period + wake-up p99.9 + 20 ms)"
           % ((rel - bad_first) * 1e3, hi * 1e3), timing=True)
    a_rel = [a for t, a in acc if bad_first + 1.0 - 0.3 < t < good_first]
    ok(a_rel and max(abs(a) for a in a_rel) < 0.3, "xbr: the brakes released during the bad checksums (|a| %.3f m/s^2)"
       % (max(abs(a) for a in a_rel) if a_rel else float("nan")))
    ok(run.stats["rx_checksum_errors"] == 50, "xbr: 50 checksum errors counted (%d)" % run.stats["rx_checksum_errors"])
    back = next((t for t, v in mode if t > good_first and v == 3), None)
    ok(back is not None, "xbr: XBR control again after valid frames return")
    off = next((t for t, v in mode if t > last and v == 0), None)
    if ok(off is not None, "xbr: EBC5 mode 0 after the XBR frames stop (timeout)"):
        d = off - last
        hi = XBR_TIMEOUT_S + EBC5_PERIOD_S + lat + 0.002
        fig("xbr.timeout_reported_ms", round(d * 1e3, 1))
        ok(XBR_TIMEOUT_S - 0.002 <= d <= hi, "xbr: timeout reported %.0f ms after the last frame (allowed %.0f..%.0f ms)"
           % (d * 1e3, (XBR_TIMEOUT_S - 0.002) * 1e3, hi * 1e3), timing=True)
        st0 = [v for t, v in state if t > off]
        ok(st0 and max(st0) == 0, "xbr: EBC5 state 0 after the timeout (the sender is not disqualified, only silent)")


ABS_CMD_ID = 0x0CFF11F9   # dbc/airbrake_ecu.dbc HIL_AbsCmd (2365526521 without bit 31)
ABS_SLIP_BOUND = 0.3      # stated: after the first cycle (1 s) above 20 km/h (test_rt_vehicle: 0.19, 0.17 with 10 ms more latency)
ABS_STOP_RATIO = 0.85     # stated: the stop with the ABS ECU is this much of the locked one or less (test: 0.83)
# The loop is judged only when the node kept its cycle: wheel speeds every 10 ms
# reach the ECU late by the wake-up latency, and its commands as late again (the
# loop's budget is 10 ms + 15 ms of solenoid delay); with a wake-up p99 beyond
# half the wheel-speed period the run cannot be judged (run.sh runs it again).
# (The locked reference is the replay, which has no clock to miss.)
ABS_WAKEUP_P99_MAX_US = 5000


def abs_stop(t_on, rows):
    """What one abs run did, decoded through the ECU DBC: stop time and distance
    from the pedal onset t_on, per-wheel slip from HIL_WheelSpeeds (10 ms)
    against HIL_Vehicle's speed (50 ms, linear between)."""
    veh = [(t, v["VehicleSpeed"], v["Distance"]) for t, m, v in rows if m == "HIL_Vehicle"]
    before = [r for r in veh if r[0] <= t_on]
    s_on = before[-1][2] if before else veh[0][2]
    stop = next((r for r in veh if r[0] > t_on and r[1] == 0.0), None)
    vt = [r[0] for r in veh]
    vv = [r[1] for r in veh]
    slip_max, slip_late, locked = 0.0, 0.0, 0
    t_end = stop[0] if stop else veh[-1][0]
    n_ws = 0
    for t, m, v in rows:
        if m != "HIL_WheelSpeeds" or not (t_on < t < t_end) or t < vt[0] or t > vt[-1]:
            continue
        n_ws += 1
        vref = interp(vt, vv, t)
        if vref <= 10.0:
            continue
        for w in ("FL", "FR", "RL", "RR"):
            sl = 1.0 - v["WheelSpeed" + w] / vref
            slip_max = max(slip_max, sl)
            if sl >= 0.99:
                locked += 1
            if t > t_on + 1.0 and vref > 20.0:
                slip_late = max(slip_late, sl)
    return {"stopped": stop is not None, "t_stop_s": (stop[0] - t_on) if stop else float("nan"),
            "s_stop_m": (stop[2] - s_on) if stop else float("nan"), "slip_max": slip_max, "slip_late": slip_late,
            "locked_samples": locked, "t_end": t_end, "wheel_frames": n_ws}


def check_abs(run, tools, out, plot):
    """ECU in the loop: the ABS ECU (abs-ecu) on mu = 0.2 from 60 km/h, checked
    through dbc/airbrake_ecu.dbc against the same run without it: `airbrake
    replay` of the pedal log the bench played, with the same database, vehicle
    and speed (nobody sends HIL_AbsCmd there). Without it a wheel locks; with it
    none locks above 10 km/h, the slip stays below ABS_SLIP_BOUND after the
    first cycle above 20 km/h, the stop is ABS_STOP_RATIO of the locked one or
    less; the node took every command (counter, checksum) and said ABS active."""
    if not common(run, 0):
        return
    top = os.path.dirname(os.path.dirname(tools.dbc))
    ecu = os.path.join(top, "dbc", "airbrake_ecu.dbc")
    inlog = os.path.join(out, "abs.log")
    off = os.path.join(out, "abs.offline.log")
    tools.run("replay", "--in", inlog, "--out", off, "--dbc", ecu, "--map", os.path.join(top, "dbc", "airbrake_ecu.map"),
              "--vehicle", os.path.join(top, "bench", "profiles", "snow_mu02.ini"), "--speed", "60",
              "--input-timeout-ms", "500")   # as scenarios/abs.sh
    r0 = abs_stop(onset(log_pedal(inlog)), tools.decode(off, ecu))
    slow = run.stats["latency"]["p99_us"] > ABS_WAKEUP_P99_MAX_US
    fig("abs.wakeup_p99_us", run.stats["latency"]["p99_us"])
    if slow:
        unbounded.add(run.name)
        print("  note: the node's wake-up p99 was %d us (the loop is judged below %d us): the ABS loop's checks depend on it"
              % (run.stats["latency"]["p99_us"], ABS_WAKEUP_P99_MAX_US))
    rows = tools.decode(run.hil_log, ecu)
    r1 = abs_stop(onset(run.pedal_rx()), rows)
    t_on = onset(run.pedal_rx())
    for k, r in (("replay, no ECU", r0), ("bench, ABS ECU", r1)):
        print("  %-14s stop %.1f m in %.2f s from the pedal, largest slip above 10 km/h %.2f, after 1 s above 20 km/h "
              "%.2f, %d wheel samples locked" % (k, r["s_stop_m"], r["t_stop_s"], r["slip_max"], r["slip_late"],
                                                 r["locked_samples"]))
    for k, r in (("plain", r0), ("abs", r1)):
        for f in ("s_stop_m", "t_stop_s", "slip_max", "slip_late"):
            fig("abs.%s.%s" % (k, f), round(r[f], 3))
    ok(r0["stopped"] and r1["stopped"], "abs: both runs stop while the pedal is held (replay %s, bench %s)"
       % (r0["stopped"], r1["stopped"]))
    ok(r0["locked_samples"] > 0, "abs: without the ABS ECU the wheels lock (%d wheel samples at slip >= 0.99 above 10 km/h)"
       % r0["locked_samples"])
    ok(r1["locked_samples"] == 0, "abs: with the ABS ECU no wheel locks above 10 km/h (%d samples at slip >= 0.99)"
       % r1["locked_samples"], timing=slow)
    ok(r1["slip_late"] < ABS_SLIP_BOUND, "abs: slip %.2f after the first cycle above 20 km/h (bound %.2f)"
       % (r1["slip_late"], ABS_SLIP_BOUND), timing=slow)
    ok(r1["s_stop_m"] < ABS_STOP_RATIO * r0["s_stop_m"], "abs: stop %.1f m with the ABS ECU, %.1f m without (%.0f %%, bound %.0f %%)"
       % (r1["s_stop_m"], r0["s_stop_m"], 100 * r1["s_stop_m"] / r0["s_stop_m"], 100 * ABS_STOP_RATIO), timing=slow)
    cmds = [t for t, fid, d, kind, dr in run.raw if fid == ABS_CMD_ID and dr == "R" and t_on < t < r1["t_end"]]
    fig("abs.commands_per_wheel_frame", round(len(cmds) / max(1, r1["wheel_frames"]), 3))
    ok(len(cmds) >= 0.9 * r1["wheel_frames"], "abs: the node received %d commands for %d wheel-speed frames during the stop"
       % (len(cmds), r1["wheel_frames"]))
    # the ECU's counter, from the record (the node's counter_errors also counts the pedal's
    # frames, which canplayer under emulation now and then delivers out of order)
    ctr = [bytes.fromhex(d)[4] & 15 for t, fid, d, kind, dr in run.raw if fid == ABS_CMD_ID and dr == "R" and len(d) == 16]
    steps = sum(1 for a, b in zip(ctr, ctr[1:]) if (b - a) % 16 != 1)
    ok(ctr and steps == 0 and run.stats["rx_checksum_errors"] == 0,
       "abs: the ECU's counter and checksum right (%d of %d commands not +1, %d checksum errors)"
       % (steps, len(ctr), run.stats["rx_checksum_errors"]))
    act = [v["ABSActive"] for t, m, v in rows if m == "EBC1" and t_on < t < r1["t_end"]]
    ok(act and max(act) == 1, "abs: EBC1 says ABS active during the stop")
    ok(run.rc.get("abs-ecu") == [["0"]], "abs: abs-ecu exited 0 after SIGTERM (got %s)" % run.rc.get("abs-ecu"))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--plot", action="store_true")
    ap.add_argument("scenarios", nargs="+")
    a = ap.parse_args()
    top = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    tools = Tools(a.build, top)
    for name in a.scenarios:
        print("-- %s" % name)
        CUR[0] = name
        try:
            run = Run(a.out, name, tools)
            wall = run.rc.get("wall")
            if wall:
                fig("%s.wall_s" % name, round(float(wall[0][1]) - float(wall[0][0]), 2))
            globals()["check_" + name](run, tools, a.out, a.plot)
        except Exception as e:  # a missing file or mark is a failed check, not a crash
            ok(False, "%s: could not check: %s: %s" % (name, type(e).__name__, e))
    with open(os.path.join(a.out, "figures.json"), "w") as f:
        json.dump(dict(figures), f, indent=1)
    with open(os.path.join(a.out, "verdict.json"), "w") as f:
        json.dump({n: verdict(n) for n in a.scenarios}, f, indent=1)
    for n in a.scenarios:
        print("verdict %-10s %s" % (n, verdict(n)))
    print("figures: %s" % os.path.join(a.out, "figures.json"))
    if failures:
        print("%d check(s) FAILED" % len(failures))
        return 1
    print("all checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
