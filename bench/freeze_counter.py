#!/usr/bin/env python3
"""Freezes the rolling counter of the pedal frames in a bench pedal log (the
monitor scenario's fault; the pedal itself comes from `airbrake pedal`).

  freeze_counter.py LOG FROM_S TO_S      (rewrites LOG in place)

HIL_PedalCmd (dbc/airbrake.dbc): PedalCmd_Counter is the low nibble of byte
4, PedalCmd_Checksum byte 7 = sum of bytes 0..6 mod 256. The first frame at
or after FROM_S (from the log's first frame) continues the sequence; the
frames after it, up to TO_S, repeat its counter with a checksum that is
right (a frozen sender, not a corrupted frame); after TO_S the counter
moves on by one per frame from there.
"""
import sys

PEDAL_ID = "0CFF10F9"


def main():
    path, t_from, t_to = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
    out, t_first, ctr, frozen, started = [], None, None, 0, False
    for n, line in enumerate(open(path).read().splitlines(), 1):
        try:
            ts, iface, frame = line.split()
            fid, data = frame.split("#")
            t = float(ts.strip("()"))
            b = bytearray.fromhex(data)
        except ValueError:
            sys.exit("freeze_counter.py: %s:%d: not a candump -L line: %s" % (path, n, line))
        if fid != PEDAL_ID or len(b) != 8:
            sys.exit("freeze_counter.py: %s:%d: not an 8-byte HIL_PedalCmd (%s) frame: %s" % (path, n, PEDAL_ID, line))
        t_first = t if t_first is None else t_first
        inside = t_from - 1e-6 <= t - t_first < t_to - 1e-6
        if ctr is None:
            ctr = b[4] & 0x0F
        elif inside and started:
            frozen += 1
        else:
            ctr = (ctr + 1) & 0x0F
        started = started or inside
        b[4] = (b[4] & 0xF0) | ctr
        b[7] = sum(b[:7]) & 0xFF
        out.append("%s %s %s#%s" % (ts, iface, fid, b.hex().upper()))
    if frozen == 0:
        sys.exit("freeze_counter.py: %s: no frames to freeze between %g and %g s" % (path, t_from, t_to))
    with open(path, "w") as f:
        f.write("\n".join(out) + "\n")


if __name__ == "__main__":
    main()
