#!/usr/bin/env python3
"""The bench's checks must be able to fail: each mutant below breaks one
thing in a copy of a run's recordings (a run whose checks passed) and
check.py must then fail, with the expected check named.

  mutants.py --build BUILD --out OUT     (run.sh all calls it after a pass)
"""
import argparse
import json
import os
import re
import shutil
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
LINE = re.compile(r"^\((\d+\.\d+)\) (\S+) ([0-9A-Fa-f]+)#(\S*)( [RT])?$")


def edit_log(path, fn):
    out = []
    with open(path) as f:
        for line in f:
            m = LINE.match(line.rstrip("\n"))
            if m:
                r = fn(float(m.group(1)), int(m.group(3), 16), m.group(4), (m.group(5) or "").strip())
                if r is None:
                    continue
                t, fid, data, dr = r
                idtxt = "%03X" % fid if len(m.group(3)) == 3 else "%08X" % fid
                line = "(%.6f) %s %s#%s%s\n" % (t, m.group(2), idtxt, data, " " + dr if dr else "")
            out.append(line)
    with open(path, "w") as f:
        f.writelines(out)


def shift_p1(dt):
    def fn(t, fid, d, dr):
        return (t + dt if fid == 0x0CFF2080 and dr == "T" else t, fid, d, dr)
    return fn


def scale_front(k):
    def fn(t, fid, d, dr):
        if fid == 0x0CFF2080 and dr == "T":
            b = bytearray.fromhex(d)
            v = min(0xFFFF, int((b[0] | b[1] << 8) * k))
            b[0], b[1] = v & 0xFF, v >> 8
            d = b.hex().upper()
        return (t, fid, d, dr)
    return fn


def clear_timeout_bit(t, fid, d, dr):
    if fid == 0x10FF2F80 and dr == "T":
        b = bytearray.fromhex(d)
        b[0] &= ~0x04 & 0xFF
        b[7] = sum(b[:7]) & 0xFF
        d = b.hex().upper()
    return (t, fid, d, dr)


def stats_edit(key, delta):
    def fn(d):
        p = os.path.join(d, "stats.json")
        s = json.load(open(p))
        s[key] += delta
        json.dump(s, open(p, "w"))
    return fn


def truncate_record(d):
    p = os.path.join(d, "hil.log")
    text = open(p).read()
    open(p, "w").write(text[:-20])


def rc_edit(name, value):
    def fn(d):
        p = os.path.join(d, "rc")
        lines = [l if not l.startswith(name + " ") else "%s %s\n" % (name, value) for l in open(p)]
        open(p, "w").writelines(lines)
    return fn


def lock_wheel_fl(every):
    """HIL_WheelSpeeds (0x0CFF230B, sent): every `every`-th frame says the front left wheel stands."""
    n = [0]

    def fn(t, fid, d, dr):
        if fid == 0x0CFF230B and dr == "T":
            n[0] += 1
            if n[0] % every == 0:
                d = "0000" + d[4:]
        return (t, fid, d, dr)
    return fn


def drop_abs_cmds(t, fid, d, dr):
    """the ABS ECU's HIL_AbsCmd (0x0CFF11F9) never reached the node"""
    return None if fid == 0x0CFF11F9 and dr == "R" else (t, fid, d, dr)


# (scenario, what breaks, edit of the scenario's directory, text a failing check contains; '|' = or)
MUTANTS = [
    ("apply", "pressures on CAN 60 ms late", lambda d: edit_log(os.path.join(d, "hil.log"), shift_p1(0.060)), "response time"),
    ("apply", "front chamber pressure 1 % high", lambda d: edit_log(os.path.join(d, "hil.log"), scale_front(1.01)), "front settled"),
    ("timeout", "status never says input timeout", lambda d: edit_log(os.path.join(d, "hil.log"), clear_timeout_bit), "InputTimeout"),
    ("badtraffic", "one wrong-DLC frame not counted", stats_edit("rx_dlc_errors", -1), "rx_dlc_errors"),
    ("badtraffic", "an error frame counted twice", stats_edit("rx_err_frames", 1), "rx_err_frames"),
    ("replay", "pressures on CAN 60 ms early", lambda d: edit_log(os.path.join(d, "hil.log"), shift_p1(-0.060)), "replay:"),
    ("shutdown", "record cut short", truncate_record, "record|hil.log"),
    ("shutdown", "non-zero exit after SIGTERM", rc_edit("hil", "1"), "exited 0"),
    ("socketcan", "test_socketcan_vcan skipped (77)", rc_edit("test_socketcan_vcan", "77"), "test_socketcan_vcan"),
    ("xbr", "a wrong checksum not counted", stats_edit("rx_checksum_errors", -1), "checksum errors"),
    ("abs", "the front left wheel stands now and then", lambda d: edit_log(os.path.join(d, "hil.log"), lock_wheel_fl(100)),
     "no wheel locks"),
    ("abs", "the ECU's commands never reached the node", lambda d: edit_log(os.path.join(d, "hil.log"), drop_abs_cmds),
     "commands for"),
]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", required=True)
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    have = set(os.listdir(os.path.join(a.out, "results")))
    bad = 0
    n = 0
    for scen, what, edit, expect in MUTANTS:
        if scen not in have:
            continue
        n += 1
        m = os.path.join(a.out, "mutants", "%d" % n)
        shutil.rmtree(m, ignore_errors=True)
        os.makedirs(os.path.join(m, "results"))
        shutil.copytree(os.path.join(a.out, "results", scen), os.path.join(m, "results", scen))
        for f in os.listdir(a.out):
            if f.endswith(".log") or f.endswith(".csv"):
                if os.path.isfile(os.path.join(a.out, f)):
                    shutil.copy(os.path.join(a.out, f), m)
        edit(os.path.join(m, "results", scen))
        r = subprocess.run([sys.executable, os.path.join(HERE, "check.py"), "--build", a.build, "--out", m, scen],
                           capture_output=True, text=True)
        fails = [l for l in r.stdout.splitlines() if l.strip().startswith("FAIL")]
        caught = r.returncode == 1 and any(e in l for l in fails for e in expect.split("|"))
        print("  %s mutant %-10s %-40s %s" % ("ok  " if caught else "FAIL", scen, what,
                                                "caught: " + fails[0].strip()[5:][:90] if caught else "NOT caught (exit %d)" % r.returncode))
        bad += 0 if caught else 1
        shutil.rmtree(m, ignore_errors=True)
    print("mutants: %d of %d caught" % (n - bad, n))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
