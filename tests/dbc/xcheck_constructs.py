#!/usr/bin/python3
"""Cross-check, construct by construct, what our parser loads from DBC files
that real users have against canmatrix (Debian python3-canmatrix 0.9.5).

For each construct of issue 13 a DBC file is generated: a few ordinary
messages (random layouts, both byte orders) around the construct. Both sides
load it; then for every message both have, the layout (ID, extended flag,
DLC, every signal's start, length, byte order, sign, factor, offset,
multiplexing) must be identical, and random frames (multiplexor values forced
into the selecting ranges 80 % of the time) must decode to the same set of
signals with the same raw values.

Where canmatrix 0.9.5 reads a construct differently, the difference is
checked exactly (not skipped) and printed as such:
  * VECTOR__INDEPENDENT_SIG_MSG: canmatrix 0.9.5 keeps it as a frame with
    extended ID 0 (its removal test compares the masked ID with 0x40000000
    and never matches); it is no frame: we drop it.
  * BU_ over several lines: canmatrix reads only the first line.
  * 29-bit ID without bit 31: canmatrix rejects the BO_ line and attaches its
    SG_ lines to the message above it; we read the 29-bit ID (warning).
  * reused ID: canmatrix attaches every CM_ SG_ by that ID to the last
    message, losing comments of the first; we attach by signal name.

Usage: xcheck_constructs.py XCHECK_EMIT [--seed N] [--frames N]
Exit status 0 when everything agrees (or differs exactly as listed).
"""
import argparse
import logging
import os
import random
import subprocess
import sys
import tempfile

import canmatrix.formats

logging.disable(logging.CRITICAL)


def moto_positions(msb, length):
    pos, p = [msb], msb
    for _ in range(length - 1):
        p = p + 15 if p % 8 == 0 else p - 1
        pos.append(p)
    return pos


def plain_message(rng, name, fid, nsig=4):
    """A BO_ block with non-overlapping signals in 8 bytes."""
    lines = ["BO_ %d %s: 8 ECU1" % (fid, name)]
    used = set()
    for k in range(nsig):
        for _ in range(50):
            length = rng.randint(1, 16)
            intel = rng.random() < 0.5
            start = rng.randint(0, 63)
            pos = list(range(start, start + length)) if intel else moto_positions(start, length)
            if max(pos) < 64 and not used & set(pos):
                used |= set(pos)
                lines.append(' SG_ %s_S%d : %d|%d@%d%s (%s,%s) [0|0] "" ECU2' % (
                    name, k, start, length, 1 if intel else 0, rng.choice("+-"),
                    rng.choice(["1", "0.5", "0.1", "2"]), rng.choice(["0", "-40", "3"])))
                break
    return lines


# Each construct: (name, DBC lines, extra check(ours, cm) -> list of problems,
# names of messages canmatrix is known not to have or to have wrong).
CONSTRUCTS = {}


def construct(f):
    CONSTRUCTS[f.__name__] = f
    return f


@construct
def independent_sig_msg():
    return (["BO_ 3221225472 VECTOR__INDEPENDENT_SIG_MSG: 0 Vector__XXX",
             ' SG_ FreeSig : 0|8@1+ (1,0) [0|0] "" Vector__XXX',
             'CM_ SG_ 3221225472 FreeSig "not in a frame";'],
            lambda o, c: (["ours has the pseudo-message"] if "VECTOR__INDEPENDENT_SIG_MSG" in o["msgs"] else []) +
            (["canmatrix 0.9.5 no longer keeps it as a frame: update the doc"]
             if "VECTOR__INDEPENDENT_SIG_MSG" not in c["msgs"] else []),
            {"VECTOR__INDEPENDENT_SIG_MSG"})


@construct
def enum_default_empty():
    return (['BA_DEF_ BO_ "GenMsgSendType" ENUM "Cyclic","Event";', 'BA_DEF_DEF_ "GenMsgSendType" "";',
             'BA_DEF_ BO_ "GenMsgCycleTime" INT 0 65535;', 'BA_DEF_DEF_ "GenMsgCycleTime" 100;'],
            None, set())


@construct
def several_m():
    return (["BO_ 700 TwoMux: 8 ECU1",
             ' SG_ MuxA M : 0|4@1+ (1,0) [0|0] "" ECU2',
             ' SG_ MuxB M : 4|4@1+ (1,0) [0|0] "" ECU2',
             ' SG_ G1 m1 : 8|8@1+ (1,0) [0|0] "" ECU2',
             ' SG_ G2 m2 : 8|16@1+ (1,0) [0|0] "" ECU2'],
            None, set())


@construct
def extended_mux():
    return (["BO_ 2147484401 ExtMux: 8 ECU1",
             ' SG_ Sw M : 0|8@1+ (1,0) [0|0] "" ECU2',
             ' SG_ Sub m3M : 8|8@1+ (1,0) [0|0] "" ECU2',
             ' SG_ Leaf m7 : 16|8@1+ (0.5,0) [0|0] "" ECU2',
             ' SG_ Other m5 : 24|8@1- (1,0) [0|0] "" ECU2',
             "SG_MUL_VAL_ 2147484401 Sub Sw 3-3;",
             "SG_MUL_VAL_ 2147484401 Leaf Sub 7-7, 9-12;",
             "SG_MUL_VAL_ 2147484401 Other Sw 5-6;"],
            None, set())


@construct
def multiline_bu():
    return (["BU_: ECU1", "   ECU2 Gateway", "   Tester"],
            lambda o, c: (["ours lacks nodes: %s" % o["nodes"]] if set(o["nodes"]) != {"ECU1", "ECU2", "Gateway", "Tester"}
                          else []) + (["canmatrix now reads all nodes: update the doc"]
                                      if {"Gateway", "Tester"} <= set(c["nodes"]) else []),
            set())


@construct
def id_without_bit31():
    return (["BO_ 418381566 NoBit31: 8 ECU1", ' SG_ Nb : 0|8@1+ (1,0) [0|0] "" ECU2',
             "BO_ 301 AfterNoBit31: 8 ECU1", ' SG_ An : 0|8@1+ (1,0) [0|0] "" ECU2',
             'CM_ BO_ 418381566 "no bit 31";'],
            lambda o, c: ([] if o["msgs"].get("NoBit31", {}).get("id") == (0x18EFFEFE, True) else
                          ["ours: NoBit31 not read as 29-bit 0x18EFFEFE: %s" % o["msgs"].get("NoBit31")]) +
            ([] if "NoBit31" not in c["msgs"] else ["canmatrix now loads NoBit31: compare it"]),
            {"NoBit31", "@above:NoBit31"})


@construct
def reused_id():
    return (["BO_ 600 First: 8 ECU1", ' SG_ F1 : 0|8@1+ (1,0) [0|0] "" ECU2',
             "BO_ 600 Second: 8 ECU1", ' SG_ S1 : 8|8@1+ (1,0) [0|0] "" ECU2',
             'CM_ SG_ 600 F1 "of the first";', 'CM_ SG_ 600 S1 "of the second";'],
            lambda o, c: ([] if o["msgs"]["First"]["sigs"]["F1"]["comment"] == "of the first" and
                          o["msgs"]["Second"]["sigs"]["S1"]["comment"] == "of the second" else ["ours lost a comment"]) +
            ([] if c["msgs"]["Second"]["sigs"]["S1"]["comment"] == "of the second" else ["canmatrix lost S1's"]),
            set())


@construct
def cm_sg_without_name():
    return (["BO_ 602 Commented: 8 ECU1", ' SG_ C1 : 0|8@1+ (1,0) [0|0] "" ECU2',
             'CM_ SG_ 602 "no signal named";', 'CM_ SG_ 602 C1 "named";'],
            lambda o, c: [] if o["msgs"]["Commented"]["sigs"]["C1"]["comment"] == "named" else ["ours lost C1's comment"],
            set())


@construct
def digit_names():
    return (["BO_ 603 2ndMessage: 8 ECU1", ' SG_ 1stSignal : 0|8@1+ (1,0) [0|0] "" ECU2',
             ' SG_ 3rd m1 : 8|8@1+ (1,0) [0|0] "" ECU2', ' SG_ Sel M : 16|8@1+ (1,0) [0|0] "" ECU2'],
            lambda o, c: [] if "2ndMessage" in o["msgs"] else ["ours lacks 2ndMessage"],
            set())


def ours_layout(emit, path):
    p = subprocess.run([emit, path, "--layout"], capture_output=True, text=True)
    if p.returncode != 0:
        raise SystemExit("xcheck_emit failed on %s: %s" % (path, p.stderr))
    out = {"nodes": [], "msgs": {}}
    cur = None
    for line in p.stdout.splitlines():
        w = line.split(" ")
        if w[0] == "NODE":
            out["nodes"].append(w[1])
        elif w[0] == "MSG":
            cur = {"id": (int(w[2], 16), w[3] == "1"), "dlc": int(w[4]), "sigs": {}, "comment": " ".join(w[5:])}
            out["msgs"][w[1]] = cur
        elif w[0] == "SIG":
            mux = w[8]
            cur["sigs"][w[1]] = {
                "layout": (int(w[2]), int(w[3]), w[4] == "1", w[5] == "-", float(w[6]), float(w[7])),
                "mux": mux if mux in ("-", "M") else (int(mux[1:].rstrip("M")), mux.endswith("M")),
                "switch": w[9], "ranges": w[10], "comment": " ".join(w[11:])}
    return out, p.stderr.count("warning:")


def cm_layout(path):
    db = next(iter(canmatrix.formats.loadp(path).values()))
    out = {"nodes": [e.name for e in db.ecus], "msgs": {}, "frames": {}}
    for f in db.frames:
        sigs = {}
        for s in f.signals:
            start = s.start_bit if s.is_little_endian else s.get_startbit(bit_numbering=1)
            if s.multiplex == "Multiplexor":
                mux = (int(s.mux_val_grp[0][0]), True) if s.muxer_for_signal else "M"
                if s.muxer_for_signal is None and s.mux_val is not None:
                    mux = "M"
            elif s.multiplex is None:
                mux = "-"
            else:
                mux = (int(s.multiplex), False)
            sigs[s.name] = {"layout": (start, s.size, bool(s.is_little_endian), bool(s.is_signed), float(s.factor),
                                       float(s.offset)),
                            "mux": mux, "switch": s.muxer_for_signal or "-",
                            "ranges": ",".join("%d-%d" % tuple(g) for g in s.mux_val_grp) or "-",
                            "comment": s.comment if s.comment else "-"}
        out["msgs"][f.name] = {"id": (f.arbitration_id.id, bool(f.arbitration_id.extended)), "dlc": f.size,
                               "sigs": sigs}
        out["frames"][f.name] = f
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("emit")
    ap.add_argument("--seed", type=int, default=20261216)
    ap.add_argument("--frames", type=int, default=40)
    args = ap.parse_args()
    rng = random.Random(args.seed)
    problems, counts = [], {"constructs": 0, "messages": 0, "signals": 0, "frames": 0, "decoded": 0,
                            "known-differences": 0, "muxed": 0}
    tmp = tempfile.mkdtemp()
    for cname, fn in CONSTRUCTS.items():
        lines, extra, cm_unreliable = fn()
        head = ['VERSION ""', "", "NS_ :", "", "BS_:", ""]
        bu = [l for l in lines if l.startswith("BU_") or l.startswith("   ")]
        body = [l for l in lines if l not in bu]
        text = head + (bu or ["BU_: ECU1 ECU2"]) + [""]
        text += plain_message(rng, "P1", 100) + [""]
        bo = [l for l in body if l.startswith("BO_") or l.startswith(" SG_")]
        rest = [l for l in body if l not in bo]
        text += bo + [""] + plain_message(rng, "P2", 2147483648 + 0x1234) + [""] + rest + [""]
        path = os.path.join(tmp, cname + ".dbc")
        with open(path, "w") as fh:
            fh.write("\n".join(text))
        ours, n_warn = ours_layout(args.emit, path)
        cm = cm_layout(path)
        counts["constructs"] += 1
        above = {n[len("@above:"):] for n in cm_unreliable if n.startswith("@above:")}
        skip = {n for n in cm_unreliable if not n.startswith("@")}
        if above:  # canmatrix attaches the SG_ of a rejected BO_ to the message above it
            names = list(ours["msgs"])
            for a in above:
                if a in names and names.index(a) > 0:
                    skip.add(names[names.index(a) - 1])
        if extra:
            probs = extra(ours, cm)
            problems += ["%s: %s" % (cname, p) for p in probs]
            counts["known-differences"] += 1
        for mname, om in ours["msgs"].items():
            if mname in skip:
                continue
            cmm = cm["msgs"].get(mname)
            if cmm is None:
                problems.append("%s: canmatrix lacks message %s" % (cname, mname))
                continue
            counts["messages"] += 1
            if (om["id"], om["dlc"]) != (cmm["id"], cmm["dlc"]):
                problems.append("%s: %s ID/DLC ours %s canmatrix %s" % (cname, mname, (om["id"], om["dlc"]),
                                                                         (cmm["id"], cmm["dlc"])))
            if set(om["sigs"]) != set(cmm["sigs"]):
                problems.append("%s: %s signals ours %s canmatrix %s" % (cname, mname, sorted(om["sigs"]),
                                                                          sorted(cmm["sigs"])))
                continue
            for sname, osig in om["sigs"].items():
                counts["signals"] += 1
                csig = cmm["sigs"][sname]
                for key in ("layout", "mux", "ranges"):
                    if osig[key] != csig[key]:
                        problems.append("%s: %s.%s %s ours %s canmatrix %s" % (cname, mname, sname, key, osig[key],
                                                                                csig[key]))
                if osig["ranges"] != "-" and osig["switch"] != csig["switch"]:
                    problems.append("%s: %s.%s switch ours %s canmatrix %s" % (cname, mname, sname, osig["switch"],
                                                                                csig["switch"]))
            # decode random frames with both; multiplexors forced to selecting values half the time
            cf = cm["frames"][mname]
            cases, wants = [], []
            switches = [s for s in cf.signals if s.multiplex == "Multiplexor"]
            selecting = {}  # switch name -> the raw values that select some signal (from the file)
            for osig in om["sigs"].values():
                if isinstance(osig["mux"], tuple) and osig["switch"] != "-":
                    vals = [osig["mux"][0]] if osig["ranges"] == "-" else \
                        [v for r in osig["ranges"].split(",") for v in range(int(r.split("-")[0]),
                                                                             int(r.split("-")[1]) + 1)]
                    selecting.setdefault(osig["switch"], set()).update(vals)
            for _ in range(args.frames):
                frame = bytearray(rng.getrandbits(8) for _ in range(om["dlc"]))
                for s in switches:
                    if rng.random() < 0.8 and selecting.get(s.name):
                        v = rng.choice(sorted(selecting[s.name]))
                        pos = list(range(s.start_bit, s.start_bit + s.size))  # our constructs use Intel switches
                        for i, p in enumerate(pos):
                            frame[p // 8] = (frame[p // 8] | (1 << (p % 8))) if (v >> i) & 1 else \
                                (frame[p // 8] & ~(1 << (p % 8)) & 0xFF)
                frame = bytes(frame)
                cases.append("D %s %s" % (mname, frame.hex().upper()))
                wants.append({k: int(v.raw_value) for k, v in cf.decode(frame).items()})
            p = subprocess.run([args.emit, path], input="\n".join(cases) + "\n", capture_output=True, text=True)
            got = p.stdout.splitlines()
            if p.returncode != 0 or len(got) != len(cases):
                problems.append("%s: emitter failed: %s" % (cname, p.stderr[-300:]))
                continue
            for case, want, line in zip(cases, wants, got):
                w = line.split()
                ours_dec = {w[i]: int(w[i + 1][1:]) for i in range(2, len(w), 3)}
                counts["frames"] += 1
                counts["decoded"] += len(ours_dec)
                counts["muxed"] += sum(1 for k in ours_dec if om["sigs"][k]["mux"] not in ("-", "M"))
                if ours_dec != want:
                    problems.append("%s: %s decoded ours %s canmatrix %s" % (cname, case, ours_dec, want))
        print("%-22s %2d messages, %d warnings from our parser" % (cname, len(ours["msgs"]), n_warn))
    print("xcheck_constructs: %(constructs)d constructs, %(messages)d messages and %(signals)d signals compared, "
          "%(frames)d frames decoded by both (%(decoded)d signal values, %(muxed)d of multiplexed signals), %(known-differences)d constructs with "
          "checked known differences" % counts)
    if counts["muxed"] < 50:
        problems.append("only %d multiplexed signal values decoded: the frames do not exercise the multiplexors"
                        % counts["muxed"])
    for p in problems[:30]:
        print("MISMATCH", p)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
