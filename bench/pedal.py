#!/usr/bin/env python3
"""Pedal logs for the bench: HIL_PedalCmd frames (dbc/airbrake.dbc) every 10 ms.

  pedal.py PROFILE --log OUT.log --csv OUT.csv [--t0 EPOCH_S] [--lead S]

PROFILE is a list of segments "kind:args" separated by '/':
  hold:level=PCT,time=S      constant travel for S seconds
  ramp:to=PCT,time=S         linear from the previous level to PCT in S seconds
  bad_checksum:level=PCT,n=N N frames whose checksum is wrong (rejected by the node)
  stuck:level=PCT,time=S     constant travel for S seconds with a frozen rolling counter
                             (the first frame continues the sequence, the rest repeat it)
Example (the bench's full application and release):
  hold:level=0,time=0.5/ramp:to=100,time=0.2/hold:level=100,time=2/ramp:to=0,time=0.3/hold:level=0,time=1.5

--log: a candump -L log canplayer plays ('(ts) vcan0 0CFF10F9#...'): PedalForce 0,
PedalTravel raw = round(pct / 0.0025), PedalCmd_Counter 0..15 rolling,
PedalCmd_Checksum = sum of bytes 0..6 mod 256 (the DBC's comment).
--csv: the same pedal as the node sees it, for `airbrake response|sim --pedal csv:`:
a staircase (each frame's value holds until the next frame), time 0 at the first
frame whose travel is > 0 (the pedal onset), header t_s,pedal_pct. Frames before
the onset are left out of the CSV (the model is at rest there in both runs).
The onset's absolute time is printed on stdout as 'onset_s <epoch>'.
"""
import argparse
import sys

PERIOD_S = 0.010
PEDAL_ID = 0x0CFF10F9  # HIL_PedalCmd, 2365526265 - 0x80000000 (extended)


def frame(pct, counter, good=True):
    raw = int(round(pct / 0.0025))
    raw = max(0, min(raw, 0xFFFF))
    b = [0, 0, raw & 0xFF, raw >> 8, counter & 0x0F, 0, 0]
    cs = sum(b) & 0xFF
    if not good:
        cs = (cs + 1) & 0xFF
    return bytes(b + [cs])


def parse_profile(spec):
    segs = []
    for part in spec.split("/"):
        kind, _, args = part.partition(":")
        kv = {}
        for a in args.split(","):
            if a:
                k, _, v = a.partition("=")
                kv[k] = float(v)
        if kind not in ("hold", "ramp", "bad_checksum", "stuck"):
            sys.exit("pedal.py: unknown segment '%s' (valid: hold, ramp, bad_checksum, stuck)" % kind)
        segs.append((kind, kv))
    return segs


def samples(segs):
    """(pct, good, frozen) per 10 ms frame; frozen: repeats the counter of the frame before."""
    out, level = [], 0.0
    for kind, kv in segs:
        if kind == "stuck":
            level = kv["level"]
            n = int(round(kv["time"] / PERIOD_S))
            out += [(level, True, False)] + [(level, True, True)] * (n - 1)
            continue
        if kind == "hold":
            level = kv["level"]
            n = int(round(kv["time"] / PERIOD_S))
            out += [(level, True, False)] * n
        elif kind == "ramp":
            n = max(1, int(round(kv["time"] / PERIOD_S)))
            start = level
            for i in range(1, n + 1):
                out.append((start + (kv["to"] - start) * i / n, True, False))
            level = kv["to"]
        else:
            out += [(kv["level"], False, False)] * int(kv["n"])
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("profile")
    ap.add_argument("--log", required=True)
    ap.add_argument("--csv")
    ap.add_argument("--t0", type=float, default=1700000000.0)
    ap.add_argument("--iface", default="vcan0")
    a = ap.parse_args()
    s = samples(parse_profile(a.profile))
    onset = None
    rows = []
    with open(a.log, "w") as f:
        ctr = -1
        for k, (pct, good, frozen) in enumerate(s):
            t = a.t0 + k * PERIOD_S
            if not frozen:
                ctr += 1
            f.write("(%.6f) %s %08X#%s\n" % (t, a.iface, PEDAL_ID, frame(pct, ctr, good).hex().upper()))
            if good and pct > 0 and onset is None:
                onset = t
            if onset is not None and good:
                rows.append((t - onset, int(round(pct / 0.0025)) * 0.0025))
    if a.csv:
        if onset is None:
            sys.exit("pedal.py: the profile never presses the pedal: no CSV")
        with open(a.csv, "w") as f:
            f.write("t_s,pedal_pct\n")
            prev = None
            for t, p in rows:
                if prev is not None and p != prev:
                    f.write("%.6f,%.4f\n" % (t - 1e-6, prev))
                f.write("%.6f,%.4f\n" % (t, p))
                prev = p
            f.write("%.6f,%.4f\n" % (rows[-1][0] + 5.0, prev))
    print("onset_s %.6f" % (onset if onset is not None else 0.0))
    print("frames %d" % len(s))


if __name__ == "__main__":
    main()
