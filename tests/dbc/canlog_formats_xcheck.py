#!/usr/bin/python3
"""Our log formats (can/canlog.h) against python-can 4.1 (Debian python3-can)
and can-utils (log2asc, asc2log) on generated logs.

A seeded random candump log (classic, 29-bit, RTR with length, CAN FD with
BRS/ESI, error frames, several interfaces; sorted by time) is the truth.
Every path must give the same frames: ID and its flags, length, data, FD
flags and the time (for ASC, which stores times relative to a start, the
time since the first frame, to the microsecond):

  A  ours candump -> ASC, read by python-can's ASCReader
  B  ours candump -> ASC, read by can-utils' asc2log, read by us
  C  can-utils' log2asc on the truth, read by our ASC reader
  D  python-can's ASCWriter on the truth, read by our ASC reader
  E  python-can's CSVWriter on the truth (frames it can carry), read by us
  F  ours candump -> CSV, read by python-can's CSVReader
  G  the truth with CRLF line ends, read by our candump reader

Known differences, checked rather than skipped: asc2log reads the date with
its locale and falls back to the current time (B compares times since the
first frame); ASC's ErrorFrame line has no error class and no data (log2asc,
python-can and we write it for every error frame; asc2log and we read it as
20000080 with 8 zero bytes), so the ASC paths compare error frames by the
error flag only; python-can's CSV has no FD flags (E and F leave out FD frames of
<= 8 bytes or with BRS/ESI, which our writer refuses with an error);
python-can's ASCReader marks a CAN FD frame of 0 bytes as remote (CAN FD has
no remote frames): A reads it as the 0-byte FD frame it is.

Usage: canlog_formats_xcheck.py CANLOG_TOOL [--seed S] [--frames N]
"""
import argparse
import os
import subprocess
import sys
import tempfile

import can

CAN_EFF, CAN_RTR, CAN_ERR = 0x80000000, 0x40000000, 0x20000000


def run(cmd, **kw):
    p = subprocess.run(cmd, capture_output=True, **kw)
    if p.returncode != 0:
        sys.exit("xcheck: %s failed (%d): %s" % (" ".join(cmd), p.returncode, p.stderr.decode(errors="replace")))
    return p.stdout.decode()


def parse_candump(text):
    """candump -L lines -> frames (dict); written independently of our C reader."""
    out = []
    for line in text.splitlines():
        line = line.rstrip("\r")
        if not line.startswith("("):
            continue
        ts, ifname, body = line.split()[:3]
        sec, usec = ts[1:-1].split(".")
        us = int(sec) * 1000000 + int(usec)
        idt, rest = body.split("#", 1)
        cid = int(idt, 16)
        fr = {"us": us, "if": ifname, "fd": False, "flags": 0}
        if len(idt) == 8 and not cid & CAN_ERR:
            cid |= CAN_EFF
        if rest.startswith("#"):
            fr["fd"] = True
            fr["flags"] = int(rest[1], 16)
            data = bytes.fromhex(rest[2:])
        elif rest[:1] in ("R", "r"):
            cid |= CAN_RTR
            data = b""
            fr["len"] = int(rest[1:2]) if rest[1:2].isdigit() else 0
        else:
            data = bytes.fromhex(rest.split("_")[0])
        fr["id"] = cid
        fr["data"] = data
        fr.setdefault("len", len(data))
        out.append(fr)
    return out


def key(fr, rel0=None, err_flag_only=False):
    cid = fr["id"]
    if err_flag_only and cid & CAN_ERR:
        cid = CAN_ERR
    us = fr["us"] - rel0 if rel0 is not None else fr["us"]
    if err_flag_only and cid & CAN_ERR:  # ASC's ErrorFrame carries no class bits, no data
        return (us, cid, 0, b"", fr["fd"], fr["flags"])
    return (us, cid, fr["len"], fr["data"], fr["fd"], fr["flags"])


def from_pycan(m, start_us=0):
    cid = m.arbitration_id | (CAN_EFF if m.is_extended_id else 0)
    if m.is_remote_frame and not m.is_fd:  # python-can reads an FD line of 0 bytes as "remote" (FD has no RTR)
        cid |= CAN_RTR
    data = bytes(m.data)
    if m.is_error_frame:
        cid = CAN_ERR | (m.arbitration_id & 0x1FFFFFFF)
    flags = (1 if m.bitrate_switch else 0) | (2 if m.error_state_indicator else 0)
    return {"us": start_us + round(m.timestamp * 1e6), "id": cid, "len": m.dlc if not m.is_remote_frame else m.dlc,
            "data": b"" if m.is_remote_frame else data, "fd": bool(m.is_fd), "flags": flags}


def to_pycan(fr):
    cid = fr["id"]
    err = bool(cid & CAN_ERR)
    return can.Message(timestamp=fr["us"] / 1e6, arbitration_id=cid & 0x1FFFFFFF, is_extended_id=bool(cid & CAN_EFF),
                       is_remote_frame=bool(cid & CAN_RTR), is_error_frame=err, dlc=fr["len"],
                       data=fr["data"] if not cid & CAN_RTR else None, is_fd=fr["fd"],
                       bitrate_switch=bool(fr["flags"] & 1), error_state_indicator=bool(fr["flags"] & 2),
                       channel=int(fr["if"][3:]) if fr["if"].startswith("can") else 0, check=False)


def compare(name, ours, theirs, problems):
    if len(ours) != len(theirs):
        problems.append("%s: %d frames vs %d" % (name, len(ours), len(theirs)))
    bad = 0
    for i, (a, b) in enumerate(zip(ours, theirs)):
        if a != b:
            bad += 1
            if bad <= 3:
                problems.append("%s: frame %d\n   got  %s\n   want %s" % (name, i, a, b))
    return len(ours)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("tool")
    ap.add_argument("--seed", type=int, default=13)
    ap.add_argument("--frames", type=int, default=400)
    args = ap.parse_args()
    tmp = tempfile.mkdtemp()
    p = lambda n: os.path.join(tmp, n)
    raw = subprocess.run([args.tool, "gen", str(args.seed), str(args.frames), p("truth.txt")],
                         capture_output=True).stdout.decode()
    # one interface per channel for the ASC paths: the generator draws many
    # names; ASC numbers channels, so map them to can0..canK in first-seen order
    lines = sorted(raw.splitlines(), key=lambda l: l.split()[0])
    names = []
    for l in lines:
        n = l.split()[1]
        if n not in names:
            names.append(n)
    ren = {n: "can%d" % i for i, n in enumerate(names)}
    truth_text = "".join("%s %s %s\n" % (l.split()[0], ren[l.split()[1]], " ".join(l.split()[2:])) for l in lines)
    with open(p("t.log"), "w") as f:
        f.write(truth_text)
    truth = parse_candump(truth_text)
    t0 = truth[0]["us"]
    start_ms = t0 - t0 % 1000  # our ASC writer's start (the date line has milliseconds)
    problems, counts = [], {}
    kinds = {"classic": 0, "ext": 0, "rtr": 0, "fd": 0, "fd-brs-esi": 0, "error": 0}
    for fr in truth:
        kinds["error" if fr["id"] & CAN_ERR else "rtr" if fr["id"] & CAN_RTR else "fd" if fr["fd"] else "classic"] += 1
        kinds["ext"] += bool(fr["id"] & CAN_EFF)
        kinds["fd-brs-esi"] += fr["fd"] and fr["flags"] != 0

    # A: ours -> ASC -> python-can
    run([args.tool, "convert", p("t.log"), p("ours.asc")])
    pa = [from_pycan(m, start_ms) for m in can.ASCReader(p("ours.asc"), relative_timestamp=True)]
    counts["A"] = compare("A ours ASC -> python-can", [key(f, None, True) for f in pa],
                          [key(f, None, True) for f in truth], problems)
    chans = [m.channel for m in can.ASCReader(p("ours.asc"))]
    if chans != [int(f["if"][3:]) for f in truth]:
        problems.append("A: channels differ")

    # B: ours -> ASC -> asc2log -> ours (times since the first frame)
    b_text = run(["asc2log", "-I", p("ours.asc")])
    pb = parse_candump(b_text)
    counts["B"] = compare("B ours ASC -> asc2log", [key(f, pb[0]["us"] - (t0 - start_ms), True) for f in pb],
                          [key(f, start_ms, True) for f in truth], problems)
    if [l.split()[1] for l in b_text.splitlines()] != [f["if"] for f in truth]:
        problems.append("B: interfaces differ")

    # C: log2asc -> ours
    with open(p("c.asc"), "w") as f:
        f.write(run(["log2asc", "-I", p("t.log")] + ["can%d" % i for i in range(len(names))]))
    run([args.tool, "convert", p("c.asc"), p("c.log")])
    pc = parse_candump(open(p("c.log")).read())
    counts["C"] = compare("C log2asc -> ours", [key(f, pc[0]["us"], True) for f in pc],
                          [key(f, t0, True) for f in truth], problems)

    # D: python-can ASCWriter -> ours
    w = can.ASCWriter(p("d.asc"))
    for fr in truth:
        w.on_message_received(to_pycan(fr))
    w.stop()
    run([args.tool, "convert", p("d.asc"), p("d.log")])
    pd = parse_candump(open(p("d.log")).read())
    counts["D"] = compare("D python-can ASC -> ours", [key(f, pd[0]["us"], True) for f in pd],
                          [key(f, t0, True) for f in truth], problems)

    # E: python-can CSVWriter -> ours; F: ours CSV -> python-can
    csv_ok = [f for f in truth if not f["fd"] or (f["len"] > 8 and f["flags"] == 0)]
    w = can.CSVWriter(p("e.csv"))
    for fr in csv_ok:
        w.on_message_received(to_pycan(fr))
    w.stop()
    run([args.tool, "convert", p("e.csv"), p("e.log")])
    pe = parse_candump(open(p("e.log")).read())
    counts["E"] = compare("E python-can CSV -> ours", [key(f) for f in pe], [key(f) for f in csv_ok], problems)
    with open(p("f.log"), "w") as f:
        f.write("".join(l + "\n" for l, fr in zip(truth_text.splitlines(), truth) if fr in csv_ok))
    run([args.tool, "convert", p("f.log"), p("f.csv")])
    pf = [from_pycan(m) for m in can.CSVReader(p("f.csv"))]
    for f in pf:  # python-can's CSV cannot say FD; our reader takes > 8 bytes as FD
        f["fd"] = f["len"] > 8
    counts["F"] = compare("F ours CSV -> python-can", [key(f) for f in pf], [key(f) for f in csv_ok], problems)
    # our CSV writer must refuse what the format cannot carry
    with open(p("g.log"), "w") as f:
        f.write("".join(l + "\n" for l, fr in zip(truth_text.splitlines(), truth) if fr not in csv_ok))
    refused = subprocess.run([args.tool, "convert", p("g.log"), p("g.csv")], capture_output=True)
    if len(truth) > len(csv_ok) and (refused.returncode == 0 or b"no CAN FD column" not in refused.stderr):
        problems.append("our CSV writer accepted an FD frame it cannot carry")

    # G: CRLF
    with open(p("crlf.log"), "w", newline="") as f:
        f.write(truth_text.replace("\n", "\r\n"))
    g_text = run([args.tool, "cat", p("crlf.log")])
    counts["G"] = compare("G CRLF candump", [key(f) for f in parse_candump(g_text)], [key(f) for f in truth], problems)

    print("canlog_formats_xcheck: %d frames (%s)" % (len(truth), ", ".join("%s %d" % kv for kv in kinds.items())))
    print("  compared: " + ", ".join("%s %d" % kv for kv in counts.items()))
    for pr in problems[:20]:
        print("MISMATCH", pr)
    if min(kinds.values()) == 0:
        print("the generated log lacks a frame kind: %s" % kinds)
        return 1
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
