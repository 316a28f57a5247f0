#!/usr/bin/env python3
"""The "ACC ECU" of the xbr bench scenario: J1939 XBR (PGN 1024) frames to the
brakes (0x0B) from 0x2A, candump -L logs for canplayer.

    xbr.py OUT_PREFIX
writes OUT_PREFIX.log, one canplayer run (a second canplayer would start
hundreds of ms later under emulation: an XBR timeout): 3 s valid, 1 s with
every checksum wrong, 1.5 s valid; -3 m/s^2, maximum mode, urgency 100 %,
every 20 ms, the message counter rolling throughout.  Written from J1939-71's
description, not from dbc/j1939_xbr.c: bytes 1-2 SPN 2920 (1/2048 m/s^2,
offset -15.687), byte 3 EBI mode | priority << 2 | control mode << 4, byte 4
urgency 0.4 %/bit, bytes 5-7 0xFF, byte 8 counter | checksum << 4 with
s = bytes 1..7 + counter + the identifier's four bytes, ((s >> 4) + s) & 15."""
import sys

ID = (3 << 26) | (0x04 << 16) | (0x0B << 8) | 0x2A
PERIOD = 0.020


def frame(counter, bad):
    raw = int(round((-3.0 + 15.687) * 2048))
    b = [raw & 0xFF, raw >> 8, 2 << 4, 250, 0xFF, 0xFF, 0xFF]
    s = sum(b) + (counter & 15) + sum((ID >> (8 * i)) & 0xFF for i in range(4))
    cks = ((s >> 4) + s) & 15
    if bad:
        cks ^= 1
    return b + [(counter & 15) | (cks << 4)]


def checksum_ok(data):
    """J1939-71's check of a received XBR frame (8 bytes)."""
    s = sum(data[:7]) + (data[7] & 15) + sum((ID >> (8 * i)) & 0xFF for i in range(4))
    return ((s >> 4) + s) & 15 == data[7] >> 4


def main():
    prefix = sys.argv[1]
    counter = 0
    with open("%s.log" % prefix, "w") as f:
        for dur, bad in ((3.0, False), (1.0, True), (1.5, False)):
            for _ in range(int(round(dur / PERIOD))):
                t = 1000.0 + counter * PERIOD
                f.write("(%.6f) vcan0 %08X#%s\n" % (t, ID, "".join("%02X" % x for x in frame(counter, bad))))
                counter += 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
