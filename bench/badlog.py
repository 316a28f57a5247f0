#!/usr/bin/env python3
"""The bad-traffic log of the bench (scenarios/badtraffic.sh), for canplayer.

  badlog.py OUT.log OUT.counts

Frames 1 ms apart; OUT.counts has 'KIND N' lines that check.py compares with
the node's statistics (stats JSON key in brackets):
  dlc 20       HIL_PedalCmd with 4 data bytes; its signals need 8 [rx_dlc_errors]
  unknown 30   IDs not in dbc/airbrake.dbc: 15 x 0x123, 15 x 0x1ABCDEF0 (29-bit) [rx_unknown_id]
  rtr 10       RTR frames with the pedal's ID [rx_rtr]
  range 10     PedalTravel raw 0xFFFF = 163.8 % (> 100 %), valid checksum [rx_range_errors]
  checksum 10  PedalTravel 50 %, checksum off by one [rx_checksum_errors]
  fd 20        CAN FD frames, 10 with the pedal's ID (vcan0 has MTU 72) [transport_fd_rejected]
The kinds are interleaved so that a node that miscounts one kind as another shows it.
"""
import sys

PEDAL = "0CFF10F9"
kinds = [
    ("dlc", 20, lambda i: PEDAL + "#0000D007"),
    ("unknown", 30, lambda i: "123#1122334455667788" if i % 2 == 0 else "1ABCDEF0#00"),
    ("rtr", 10, lambda i: PEDAL + "#R"),
    ("range", 10, lambda i: PEDAL + "#0000FFFF000000FE"),
    ("checksum", 10, lambda i: PEDAL + "#0000204E0000006F"),
    ("fd", 20, lambda i: PEDAL + "##10000204E0000006E" if i % 2 == 0 else "321##1112233445566778899AABBCCDDEEFF00"),
]
frames = []
left = {k: n for k, n, _ in kinds}
i = 0
while any(left.values()):
    for k, n, f in kinds:
        if left[k]:
            frames.append(f(n - left[k]))
            left[k] -= 1
with open(sys.argv[1], "w") as out:
    for j, fr in enumerate(frames):
        out.write("(%.6f) vcan0 %s\n" % (1700000000.0 + j * 0.001, fr))
with open(sys.argv[2], "w") as out:
    for k, n, _ in kinds:
        out.write("%s %d\n" % (k, n))
