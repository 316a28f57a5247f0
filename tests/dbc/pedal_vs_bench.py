#!/usr/bin/python3
"""The bench's pedal logs are what its scenarios need: bench/pedal_logs.sh
(airbrake pedal, the one --pedal grammar, plus freeze_counter.py for the
monitor's frozen counter) must write, for every log the scenarios play, the
frames computed here independently from the scenario's plan: HIL_PedalCmd
(extended ID 0x0CFF10F9) every 10 ms from t0 = 1700000000 s, PedalTravel raw
= round(pct / 0.0025), PedalForce 0, the rolling counter 0..15 (frozen where
the plan says, continuing from there), checksum = sum of bytes 0..6 mod 256
(dbc/airbrake.dbc's comment). Frame k carries the level at the end of its
10 ms; a ramp is linear from the previous level. Byte for byte.

Usage: pedal_vs_bench.py AIRBRAKE SOURCE_DIR
"""
import os
import re
import subprocess
import sys
import tempfile

P = 0.010
T0 = 1700000000.0
PEDAL_ID = 0x0CFF10F9

# (kind, level %, seconds) per scenario log (bench/scenarios/*.sh);
# "stuck": the level held with the counter frozen after its first frame
PLAN = {
    "apply": [("hold", 0, 0.5), ("ramp", 100, 0.2), ("hold", 100, 2), ("ramp", 0, 0.3), ("hold", 0, 1.5)],
    "timeout_a": [("hold", 0, 0.3), ("ramp", 60, 0.2), ("hold", 60, 1.5)],
    "timeout_b": [("hold", 60, 1.5), ("ramp", 0, 0.3), ("hold", 0, 0.5)],
    "steady": [("hold", 0, 0.3), ("ramp", 50, 0.2), ("hold", 50, 8.5)],
    "steady_short": [("hold", 50, 3)],
    "replay": [("hold", 0, 0.3), ("ramp", 40, 0.3), ("hold", 40, 1), ("ramp", 80, 0.2), ("hold", 80, 1),
               ("ramp", 0, 0.4), ("hold", 0, 1)],
    "stuck": [("hold", 0, 0.3), ("ramp", 80, 0.2), ("hold", 80, 0.3), ("stuck", 80, 1), ("hold", 80, 1),
              ("ramp", 0, 0.3), ("hold", 0, 0.3)],
    "stall": [("hold", 0, 0.3), ("ramp", 60, 0.2), ("hold", 60, 2.5)],
    "abs": [("hold", 0, 0.3), ("ramp", 100, 0.2), ("hold", 100, 12.7)],
    "faultcmd": [("hold", 0, 0.3), ("ramp", 80, 0.2), ("hold", 80, 5.5)],
}


def frames(plan):
    """(pct, frozen) per 10 ms frame."""
    out, level = [], 0.0
    for kind, to, secs in plan:
        n = max(1, int(round(secs / P)))
        if kind == "ramp":
            out += [(level + (to - level) * i / n, False) for i in range(1, n + 1)]
        else:
            out += [(float(to), kind == "stuck" and i > 0) for i in range(n)]
        level = to
    return out


def expected_log(plan):
    lines, ctr = [], -1
    for k, (pct, frozen) in enumerate(frames(plan)):
        if not frozen:
            ctr += 1
        raw = max(0, min(int(round(pct / 0.0025)), 0xFFFF))
        b = [0, 0, raw & 0xFF, raw >> 8, ctr & 0x0F, 0, 0]
        b.append(sum(b) & 0xFF)
        lines.append("(%.6f) vcan0 %08X#%s" % (T0 + k * P, PEDAL_ID, bytes(b).hex().upper()))
    return lines


def main():
    airbrake, src = sys.argv[1], sys.argv[2]
    tmp = tempfile.mkdtemp()
    r = subprocess.run(["bash", os.path.join(src, "bench/pedal_logs.sh"), airbrake, tmp], capture_output=True, text=True)
    if r.returncode != 0:
        print(r.stdout + r.stderr)
        sys.exit("pedal_vs_bench: bench/pedal_logs.sh failed (exit %d)" % r.returncode)
    made = sorted(f[:-4] for f in os.listdir(tmp) if f.endswith(".log"))
    bad = []
    if made != sorted(PLAN):
        bad.append("logs made %s, planned %s" % (made, sorted(PLAN)))
    played = set()
    for f in os.listdir(os.path.join(src, "bench/scenarios")):
        text = open(os.path.join(src, "bench/scenarios", f)).read()
        played |= set(re.findall(r"\$DATA/(\w+)\.log", text)) - {"bad", "xbr"}   # bad.log: badlog.py; xbr.log: the ACC ECU of xbr.py
    if played != set(PLAN):
        bad.append("the scenarios play %s, planned %s" % (sorted(played), sorted(PLAN)))
    compared = 0
    for name, plan in sorted(PLAN.items()):
        path = os.path.join(tmp, name + ".log")
        if not os.path.exists(path):
            continue
        a, b = open(path).read().splitlines(), expected_log(plan)
        diff = [i for i, (x, y) in enumerate(zip(a, b)) if x != y]
        if len(a) != len(b) or diff:
            bad.append("%s: %d frames, %d planned, %d differ%s" % (name, len(a), len(b), len(diff),
                       ("; first: %s | %s" % (a[diff[0]], b[diff[0]])) if diff else ""))
        else:
            print("same %4d frames: %s" % (len(b), name))
        compared += len(b)
    for x in bad:
        print("MISMATCH", x)
    print("pedal_vs_bench: %d logs, %d frames compared" % (len(PLAN), compared))
    return 1 if bad or compared == 0 else 0


if __name__ == "__main__":
    sys.exit(main())
