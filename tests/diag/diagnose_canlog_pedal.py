#!/usr/bin/python3
"""diagnose_canlog_pedal -- the pedal in a candump log is diagnose's pedal channel.

A log as a bench records it: `airbrake pedal` writes the pedal frames
(HIL_PedalCmd every 10 ms, a 0.2 s ramp at 0.1 s), `airbrake replay` runs the
HIL node on them and writes the pressures it sends; the pressure frames are
then delayed by 40 ms (a delay common to every channel: a gateway's latency,
a late valve command) and merged with the pedal frames by timestamp.

  - m0 (pedal + pressures, no extra delay) and m40 (pedal + pressures 40 ms
    late), diagnosed in the thesis mode with the same --pedal: t0 comes from
    the pedal (t0_source "pedal"), the first effect selected is a delay common
    to every channel (transport_delay on both circuits, or channel_skew on
    every recorded channel), and the two fitted delays differ by the 40 ms
    within 1 ms (m0's own delay is the node's: it holds each 10 ms pedal
    frame, and acts at its next 1 ms cycle);
  - the pressures alone (no pedal frames), through `compare`: t0 from the
    pressure rise, and the note that a common delay cannot be told from a
    later trigger.

usage: diagnose_canlog_pedal.py --binary build/airbrake
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

PEDAL = "ramp:at=0.1,time=0.2"
SHIFT_S = 0.040


def run(cmd):
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit("FAIL: %s\n%s%s" % (" ".join(cmd), p.stdout, p.stderr))
    return p.stdout


def shifted(path, out, dt):
    with open(path) as f, open(out, "w") as g:
        for line in f:
            ts, rest = line.split(" ", 1)
            sec, usec = ts.strip("()").split(".")
            us = int(sec) * 1000000 + int(usec) + round(dt * 1e6)
            g.write("(%d.%06d) %s" % (us // 1000000, us % 1000000, rest))


def merged(paths, out):
    lines = []
    for p in paths:
        with open(p) as f:
            lines += [(float(l.split(" ", 1)[0].strip("()")), i, l) for i, l in enumerate(f)]
    lines.sort(key=lambda x: (x[0], x[1]))
    with open(out, "w") as g:
        g.writelines(l for _, _, l in lines)


def common_delay(res):
    """The fitted value of the first selected effect if it delays every recorded channel alike."""
    if not res["selected"]:
        return None, "nothing selected"
    s = res["selected"][0]
    if s["effect"] == "transport_delay" and s["circuit"] == "both":
        return s["params"]["tau"], s
    if s["effect"] == "channel_skew" and s["circuit"] == "both" and set(s["channels"]) == set(res["channels"]):
        return s["params"]["skew"], s
    return None, s


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--binary", required=True)
    a = ap.parse_args()
    ab = a.binary
    d = tempfile.mkdtemp(prefix="airbrake-canpedal-")
    p, o, o40 = (os.path.join(d, n) for n in ("pedal.log", "out.log", "out40.log"))
    run([ab, "pedal", "--mode", "thesis", "--pedal", PEDAL, "--out", p, "--duration", "2.5"])
    run([ab, "replay", "--mode", "thesis", "--in", p, "--out", o, "--tail", "0.3"])
    shifted(o, o40, SHIFT_S)
    m0, m40 = os.path.join(d, "m0.log"), os.path.join(d, "m40.log")
    merged([p, o], m0)
    merged([p, o40], m40)
    fails = 0
    got = {}
    for name, log in (("m0", m0), ("m40", m40)):
        res = json.loads(run([ab, "diagnose", "--json", "--mode", "thesis", "--vehicle", "serial", "--pedal", PEDAL,
                              "--max-effects", "1", "--measured", log]))
        delay, what = common_delay(res)
        ok = res["t0_source"] == "pedal" and delay is not None
        print("%s %s: t0 from %s, first effect %s" % ("ok  " if ok else "FAIL", name, res["t0_source"],
                                                     what if delay is None else "%s = %.3f ms" % (what["effect"], delay * 1e3)))
        fails += not ok
        got[name] = delay
    if got["m0"] is not None and got["m40"] is not None:
        diff = got["m40"] - got["m0"]
        ok = abs(diff - SHIFT_S) <= 1e-3
        print("%s the pressures 40 ms late: the fitted common delay grows by %.3f ms (40 +- 1)" % ("ok  " if ok else "FAIL",
                                                                                            diff * 1e3))
        fails += not ok
    res = json.loads(run([ab, "compare", "--json", "--mode", "thesis", "--vehicle", "serial", "--pedal", PEDAL,
                          "--measured", o40]))
    src = res.get("t0_source")
    ok = src == "pressure rise" and "note" in res
    print("%s pressures alone: t0 from %s; note: %s" % ("ok  " if ok else "FAIL", src, res.get("note")))
    fails += not ok
    return 1 if fails else 0


if __name__ == "__main__":
    sys.exit(main())
