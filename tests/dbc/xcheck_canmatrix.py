#!/usr/bin/python3
"""Cross-check our DBC parser and codec against canmatrix (an independent
implementation, Debian python3-canmatrix 0.9.5).

Generates random DBC files (both byte orders, signed/unsigned, odd start bits,
lengths 1..64, factors/offsets, IEEE float/double, multiplexing, standard and
extended IDs, DLC 1..64), loads each with canmatrix.formats.loadp, feeds cases
to our `xcheck_emit` program and compares:

  E  encode of one physical value into a zeroed frame: bytes must be identical.
     Values are exact grid points raw*factor+offset, and grid points moved by
     less than half a step (rounding: expected raw computed here with Decimal
     ROUND_HALF_UP, independently of both implementations).
  R  insertion of an arbitrary raw bit pattern (all 64-bit values): bytes identical.
     (E and R use canmatrix Frame.signals_to_bytes, the packer under
     Frame.encode, so a multiplexed signal can be placed alone.)
  M  encode of a whole message (multiplexed: the selected group): bytes identical.
  D  decode of random frames: the set of decoded signals must be identical
     (multiplexing), raw values identical, physical values within the error
     bound of double arithmetic (see phys_bound), floats bit-identical.

With --dbc FILE (repeatable), also decodes random frames for every message of
an existing DBC file with both implementations (a real-world file: Debian's
canmatrix ships j1939.dbc) and compares every signal both decode; signals
only one side decodes are counted and printed (we skip, with a warning,
signals our codec cannot represent, e.g. 1600-bit text fields).

Usage: xcheck_canmatrix.py XCHECK_EMIT [--seed N] [--files N] [--messages N] [--dbc FILE]
Exit status 0 when every case agrees, 1 on any mismatch (first ones printed).

Known canmatrix 0.9.5 behaviours this script works around, narrowly:
  * Signal.phys2raw truncates ((value - offset) / factor, then int()), it does
    not round: for non-grid values we compute the rounded raw ourselves and give
    canmatrix raw values (Frame.encode takes raw values: canmatrix/canmatrix.py, Frame.encode).
  * canmatrix does not saturate; saturation is covered by test_dbc_codec.
  * canmatrix phys2raw on floats mixes float and Decimal; we pass Decimal values.
Domain limits that are properties of a double-valued API, not tolerances:
  * physical-path (E, M) raws are exactly representable: |raw| <= 2^44 for
    general factors (so the double error stays far below half a step), or at
    most 53 significant bits when factor is a power of two and offset is 0.
    The R cases cover all 64-bit raw patterns.
  * float signals use factor 1 or a power of two and offset 0, so both sides'
    arithmetic is exact and bit-identical results are required.
"""
import argparse
import decimal
import math
import os
import random
import re
import struct
import subprocess
import sys
import tempfile
from decimal import Decimal

import canmatrix.formats

decimal.getcontext().prec = 80

FACTORS = ["1", "0.1", "0.025", "0.4", "0.5", "2", "4", "0.001", "1.5", "0.0625",
           "0.00390625", "10", "0.2", "0.05", "1e-06", "7.3", "0.125", "3", "0.01", "128"]
POW2_FACTORS = {"1", "0.5", "2", "4", "0.0625", "0.00390625", "0.125", "128"}
OFFSETS = ["0", "0", "0", "-40", "-273.15", "100", "-1000", "0.5", "-0.125", "12.7", "-3200"]
FLOAT_FACTORS = ["1", "1", "0.5", "2", "0.0625"]
DLCS = [1, 2, 3, 4, 5, 6, 7, 8, 8, 8, 8, 8, 12, 16, 24, 32, 48, 64]


def moto_positions(msb, length):
    pos = [msb]
    p = msb
    for _ in range(length - 1):
        p = p + 15 if p % 8 == 0 else p - 1
        pos.append(p)
    return pos


def place(rng, used, nbits, length, intel):
    """Pick a start bit for a signal of `length` bits that avoids `used`."""
    for _ in range(40):
        if intel:
            if length > nbits:
                return None
            start = rng.randrange(0, nbits - length + 1)
            bits = list(range(start, start + length))
        else:
            start = rng.randrange(0, nbits)
            bits = moto_positions(start, length)
            if max(bits) >= nbits:
                continue
        if used.isdisjoint(bits):
            used.update(bits)
            return start
    return None


class Sig:
    pass


def make_signal(rng, name, used, nbits, mux=""):
    s = Sig()
    s.name = name
    s.mux = mux
    s.intel = rng.random() < 0.5
    r = rng.random()
    s.vtype = 0
    if mux == "M":
        s.length = rng.randint(1, 8)
    elif r < 0.12 and nbits >= 32:
        s.vtype, s.length = 1, 32
    elif r < 0.20 and nbits >= 64:
        s.vtype, s.length = 2, 64
    else:
        # favour short signals but reach 64
        s.length = rng.choice([rng.randint(1, 16), rng.randint(1, 32), rng.randint(1, 64)])
        s.length = min(s.length, nbits)
    s.signed = s.vtype == 0 and mux != "M" and rng.random() < 0.5
    if s.vtype:
        s.factor, s.offset = rng.choice(FLOAT_FACTORS), "0"
    elif mux == "M":
        s.factor, s.offset = "1", "0"
    else:
        s.factor, s.offset = rng.choice(FACTORS), rng.choice(OFFSETS)
    s.start = place(rng, used, nbits, s.length, s.intel)
    return s if s.start is not None else None


def make_db(rng, n_msgs):
    msgs = []
    ids = set()
    for mi in range(n_msgs):
        m = Sig()
        m.name = "M%d" % mi
        while True:
            m.ext = rng.random() < 0.5
            m.id = rng.randrange(0, 1 << 29) if m.ext else rng.randrange(0, 1 << 11)
            if (m.id, m.ext) not in ids:
                ids.add((m.id, m.ext))
                break
        m.dlc = rng.choice(DLCS)
        nbits = m.dlc * 8
        used = set()
        m.signals = []
        m.groups = []
        k = 0
        if rng.random() < 0.25 and nbits >= 8:
            mx = make_signal(rng, "MX", used, nbits, "M")
            if mx:
                m.signals.append(mx)
                base = set(used)
                ng = rng.randint(1, 3)
                values = rng.sample(range(0, 1 << mx.length), min(ng, 1 << mx.length))
                for v in values:
                    gused = set(base)
                    for _ in range(rng.randint(1, 3)):
                        s = make_signal(rng, "S%d" % k, gused, nbits, "m%d" % v)
                        k += 1
                        if s:
                            m.signals.append(s)
                    used |= gused
                m.groups = values
        for _ in range(rng.randint(1, 8)):
            s = make_signal(rng, "S%d" % k, used, nbits)
            k += 1
            if s:
                m.signals.append(s)
        if m.signals:
            msgs.append(m)
    return msgs


def dbc_text(msgs):
    out = ['VERSION "xcheck"', "", "NS_ :", "\tCM_", "", "BS_:", "", "BU_: N1", ""]
    vt = []
    for m in msgs:
        fid = m.id | (0x80000000 if m.ext else 0)
        out.append("BO_ %d %s: %d N1" % (fid, m.name, m.dlc))
        for s in m.signals:
            mux = (" " + s.mux) if s.mux else ""
            out.append(' SG_ %s%s : %d|%d@%d%s (%s,%s) [0|0] "u" N1' % (
                s.name, mux, s.start, s.length, 1 if s.intel else 0, "-" if s.signed else "+",
                s.factor, s.offset))
            if s.vtype:
                vt.append("SIG_VALTYPE_ %d %s : %d;" % (fid, s.name, s.vtype))
        out.append("")
    out += vt
    return "\n".join(out) + "\n"


def raw_range(s):
    if s.signed:
        return -(1 << (s.length - 1)), (1 << (s.length - 1)) - 1
    return 0, (1 << s.length) - 1


def phys_raw(rng, s):
    """A raw value whose physical value a double represents well enough (see docstring)."""
    lo, hi = raw_range(s)
    if s.factor in POW2_FACTORS and s.offset == "0":
        r = rng.randint(lo, hi)
        if abs(r) >= 1 << 53:  # keep 53 significant bits: exactly representable
            shift = abs(r).bit_length() - 53
            r = (abs(r) >> shift << shift) * (1 if r >= 0 else -1)
        return r
    lim = 1 << 44
    return rng.randint(max(lo, -lim), min(hi, lim))


def dstr(d):
    return format(d, "f") if abs(d.adjusted()) < 30 else str(d)


def float_value(rng, s):
    e = rng.randint(-30, 30) if s.vtype == 1 else rng.randint(-300, 300)
    v = rng.uniform(-10, 10) * 10.0 ** e
    if s.vtype == 1:
        v = struct.unpack(">f", struct.pack(">f", v))[0] if rng.random() < 0.5 else v
    return v


def phys_bound(raw, f, o, exact):
    """Error bound of our raw*factor+offset in doubles vs the exact decimal:
    rounding of raw (when > 2^53), of factor, of the product, of offset and of
    the sum, each at most 2^-53 relative: <= 2^-52*(2|raw*f| + |o| + |exact|)."""
    return float(Decimal(2) ** -52 * (2 * abs(raw * f) + abs(o) + abs(exact))) + 5e-324


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("emit")
    ap.add_argument("--seed", type=int, default=20261214)
    ap.add_argument("--files", type=int, default=25)
    ap.add_argument("--messages", type=int, default=40)
    ap.add_argument("--keep", help="write the DBC files here and keep them")
    ap.add_argument("--dbc", action="append", default=[], help="also cross-check decoding on this DBC file")
    args = ap.parse_args()
    rng = random.Random(args.seed)
    counts = {"E": 0, "R": 0, "M": 0, "D-frames": 0, "D-signals": 0}
    feats = {"intel": 0, "motorola": 0, "signed": 0, "float": 0, "double": 0, "muxed": 0,
             "len64": 0, "extended": 0}
    failures = []

    def bad(msg):
        if len(failures) < 20:
            failures.append(msg)
        else:
            failures.append(None)

    with tempfile.TemporaryDirectory() as tmpd:
        tmp = args.keep or tmpd
        os.makedirs(tmp, exist_ok=True)
        for fi in range(args.files):
            msgs = make_db(rng, args.messages)
            path = os.path.join(tmp, "x%d.dbc" % fi)
            with open(path, "w") as fh:
                fh.write(dbc_text(msgs))
            db = next(iter(canmatrix.formats.loadp(path).values()))
            cases = []  # (kind, line, check(result_line))
            for m in msgs:
                cf = db.frame_by_name(m.name)
                assert cf is not None, m.name
                if cf.arbitration_id.id != m.id or bool(cf.arbitration_id.extended) != m.ext:
                    bad("%s: canmatrix ID %x ext %s, expected %x %s" % (m.name, cf.arbitration_id.id,
                        cf.arbitration_id.extended, m.id, m.ext))
                feats["extended"] += m.ext
                csig = {s.name: cf.signal_by_name(s.name) for s in m.signals}
                for s in m.signals:
                    feats["intel" if s.intel else "motorola"] += 1
                    feats["signed"] += s.signed
                    feats["float"] += s.vtype == 1
                    feats["double"] += s.vtype == 2
                    feats["muxed"] += bool(s.mux) and s.mux != "M"
                    feats["len64"] += s.length == 64
                    f, o = Decimal(s.factor), Decimal(s.offset)
                    if s.vtype:
                        v = float_value(rng, s)
                        raw = csig[s.name].phys2raw(Decimal(v))
                        want = bytes(cf.signals_to_bytes({s.name: raw})).hex().upper()
                        cases.append(("E %s %s %r" % (m.name, s.name, v), want, s.name))
                    else:
                        r = phys_raw(rng, s)
                        want = bytes(cf.signals_to_bytes({s.name: csig[s.name].phys2raw(Decimal(r) * f + o)})).hex().upper()
                        cases.append(("E %s %s %s" % (m.name, s.name, dstr(Decimal(r) * f + o)), want, s.name))
                        # off-grid: less than half a step away; expected raw by Decimal rounding
                        delta = Decimal(rng.randint(-450000, 450000)) / Decimal(1000000)
                        r2 = phys_raw(rng, s)
                        phys = (Decimal(r2) + delta) * f + o
                        rr = int(((phys - o) / f).to_integral_value(rounding=decimal.ROUND_HALF_UP))
                        lo, hi = raw_range(s)
                        rr = min(max(rr, lo), hi)
                        want = bytes(cf.signals_to_bytes({s.name: rr})).hex().upper()
                        cases.append(("E %s %s %s" % (m.name, s.name, dstr(phys)), want, s.name))
                    bits = rng.getrandbits(s.length)
                    if s.vtype == 0:
                        val = bits - (1 << s.length) if s.signed and bits >> (s.length - 1) else bits
                    else:
                        fmt = ">f" if s.vtype == 1 else ">d"
                        val = struct.unpack(fmt, bits.to_bytes(s.length // 8, "big"))[0]
                        if math.isnan(val):  # canmatrix packs via struct: NaN payloads do not survive
                            continue
                    want = bytes(cf.signals_to_bytes({s.name: val})).hex().upper()
                    cases.append(("R %s %s %x" % (m.name, s.name, bits), want, s.name))
                # whole message
                vals, data = [], {}
                muxv = rng.choice(m.groups) if m.groups and rng.random() < 0.9 else None
                for s in m.signals:
                    if s.mux == "M":
                        r = muxv if muxv is not None else rng.randint(0, (1 << s.length) - 1)
                        muxv = r
                        vals.append(str(r))
                        data[s.name] = r
                    elif s.vtype:
                        v = float_value(rng, s)
                        vals.append(repr(v))
                        data[s.name] = csig[s.name].phys2raw(Decimal(v))
                    else:
                        f, o = Decimal(s.factor), Decimal(s.offset)
                        r = phys_raw(rng, s)
                        vals.append(dstr(Decimal(r) * f + o))
                        data[s.name] = r
                want = bytes(cf.encode(data)).hex().upper()
                cases.append(("M %s %s" % (m.name, " ".join(vals)), want, None))
                for _ in range(4):
                    frame = bytes(rng.getrandbits(8) for _ in range(m.dlc))
                    if m.groups and rng.random() < 0.7:  # make the multiplexor hit a group
                        mx = m.signals[0]
                        tmp_frame = bytearray(frame)
                        pos = list(range(mx.start, mx.start + mx.length)) if mx.intel else \
                            list(reversed(moto_positions(mx.start, mx.length)))
                        v = rng.choice(m.groups)
                        for i, p in enumerate(pos):
                            if (v >> i) & 1:
                                tmp_frame[p // 8] |= 1 << (p % 8)
                            else:
                                tmp_frame[p // 8] &= ~(1 << (p % 8)) & 0xFF
                        frame = bytes(tmp_frame)
                    dec = cf.decode(frame)
                    cases.append(("D %s %s" % (m.name, frame.hex().upper()), (dec, m), None))
            proc = subprocess.run([args.emit, path], input="\n".join(c[0] for c in cases) + "\n",
                                  capture_output=True, text=True)
            if proc.returncode != 0:
                print(proc.stderr)
                print("xcheck: emitter failed on", path)
                return 1
            lines = proc.stdout.splitlines()
            if len(lines) != len(cases):
                print("xcheck: %d results for %d cases" % (len(lines), len(cases)))
                return 1
            for (inp, want, sname), got in zip(cases, lines):
                kind = inp[0]
                parts = got.split()
                if kind in "ERM":
                    counts[kind] += 1
                    if parts[1] != want:
                        bad("%s: %s\n   ours      %s\n   canmatrix %s" % (path, inp[:200], parts[1], want))
                    if kind == "E" and parts[2] != "0":
                        bad("%s: %s: status %s (expected 0: no saturation)" % (path, inp[:200], parts[2]))
                    continue
                dec, m = want
                counts["D-frames"] += 1
                ours = {}
                i = 2
                while i < len(parts):
                    ours[parts[i]] = (parts[i + 1], float(parts[i + 2]))
                    i += 3
                if set(ours) != set(dec):
                    bad("%s: %s: decoded signals ours %s canmatrix %s" % (path, inp, sorted(ours), sorted(dec)))
                    continue
                sigs = {s.name: s for s in m.signals}
                for name, ds in dec.items():
                    counts["D-signals"] += 1
                    s = sigs[name]
                    oraw, ophys = ours[name]
                    if s.vtype:
                        theirs = float(ds.raw_value) * float(Decimal(s.factor))
                        same = (math.isnan(theirs) and math.isnan(ophys)) or theirs == ophys
                        if not same:
                            bad("%s: %s: %s phys ours %r canmatrix %r" % (path, inp, name, ophys, theirs))
                        continue
                    raw = int(ds.raw_value)
                    if int(oraw[1:]) != raw:
                        bad("%s: %s: %s raw ours %s canmatrix %d" % (path, inp, name, oraw, raw))
                        continue
                    exact = Decimal(raw) * Decimal(s.factor) + Decimal(s.offset)
                    if Decimal(ds.phys_value) != exact:
                        bad("%s: %s: canmatrix phys %s differs from exact %s" % (path, inp, ds.phys_value, exact))
                    err = abs(Decimal(ophys) - exact)
                    if err > Decimal(phys_bound(raw, Decimal(s.factor), Decimal(s.offset), exact)):
                        bad("%s: %s: %s phys ours %r exact %s (error %s)" % (path, inp, name, ophys, exact, err))
    for path in args.dbc:
        # canmatrix renames signals and messages after their "System*LongSymbol"
        # attributes; we keep the SG_/BO_ names. Give canmatrix a copy without
        # those attributes so both sides use the same names (layout untouched).
        text = open(path, encoding="latin-1").read().splitlines(True)
        cm_path = os.path.join(tempfile.mkdtemp(), "cm.dbc")
        with open(cm_path, "w", encoding="latin-1") as fh:
            fh.writelines(l for l in text if not re.match(r'BA_ +"System(Signal|Message)LongSymbol"', l))
        # A message with two SG_ of the same name is ambiguous: we keep the first
        # (with a warning), canmatrix the last. Those names are not compared.
        dups, cur, seen = set(), None, set()
        for l in text:
            mm = re.match(r"BO_ +\d+ +(\w+)", l)
            if mm:
                cur, seen = mm.group(1), set()
            ms = re.match(r"\s+SG_ +(\w+)", l)
            if ms and cur:
                if ms.group(1) in seen:
                    dups.add((cur, ms.group(1)))
                seen.add(ms.group(1))
        db = next(iter(canmatrix.formats.loadp(cm_path).values()))
        cases = []
        for cf in db.frames:
            for _ in range(4):
                frame = bytes(rng.getrandbits(8) for _ in range(cf.size))
                try:
                    dec = cf.decode(frame)
                except Exception as e:  # canmatrix cannot decode this frame: not comparable
                    counts.setdefault("real-undecodable", 0)
                    counts["real-undecodable"] += 1
                    continue
                cases.append(("D %s %s" % (cf.name, frame.hex().upper()), dec, cf))
        proc = subprocess.run([args.emit, path], input="\n".join(c[0] for c in cases) + "\n",
                              capture_output=True, text=True)
        if proc.returncode != 0:
            print(proc.stderr)
            return 1
        only_cm, only_us, nsig = set(), set(), 0
        for (inp, dec, cf), got in zip(cases, proc.stdout.splitlines()):
            parts = got.split()
            ours = {parts[i]: (parts[i + 1], float(parts[i + 2])) for i in range(2, len(parts), 3)}
            only_cm |= {(cf.name, n) for n in set(dec) - set(ours)}
            nsig_dup = len([n for n in set(ours) & set(dec) if (cf.name, n) in dups])
            counts["real-dup-skipped"] = counts.get("real-dup-skipped", 0) + nsig_dup
            only_us |= {(cf.name, n) for n in set(ours) - set(dec)}
            for name in set(ours) & set(dec):
                if (cf.name, name) in dups:
                    continue
                ds, (oraw, ophys) = dec[name], ours[name]
                sg = cf.signal_by_name(name)
                nsig += 1
                if sg.is_float:
                    if not (float(ds.phys_value) == ophys or (math.isnan(ophys) and math.isnan(float(ds.phys_value)))):
                        bad("%s: %s: %s phys ours %r canmatrix %r" % (path, inp, name, ophys, ds.phys_value))
                    continue
                raw = int(ds.raw_value)
                if int(oraw[1:]) != raw:
                    bad("%s: %s: %s raw ours %s canmatrix %d" % (path, inp, name, oraw, raw))
                    continue
                exact = Decimal(ds.phys_value)
                if abs(Decimal(ophys) - exact) > Decimal(phys_bound(raw, Decimal(sg.factor), Decimal(sg.offset), exact)):
                    bad("%s: %s: %s phys ours %r canmatrix %s" % (path, inp, name, ophys, exact))
        counts["D-frames"] += len(cases)
        counts["D-signals"] += nsig
        print("xcheck: %s: %d messages, %d frames, %d signal decodes compared; signals only canmatrix decodes: %d %s; "
              "only we decode: %d %s" % (path, len(db.frames), len(cases), nsig, len(only_cm), sorted(only_cm)[:6],
                                         len(only_us), sorted(only_us)[:6]))
        print("xcheck: %s: %d decodes of duplicate-name signals not compared (%d names)" % (
            path, counts.get("real-dup-skipped", 0), len(dups)))
        skipped = set((m, sg) for sg, m in re.findall(r"signal '(\w+)' of message '(\w+)': .*; signal skipped",
                                                     proc.stderr))
        if only_cm - skipped:
            bad("%s: canmatrix decodes signals we neither decode nor warned about: %s" % (
                path, sorted(only_cm - skipped)[:10]))
        if only_us:
            bad("%s: we decode signals canmatrix does not: %s" % (path, sorted(only_us)[:10]))
    n_cases = sum(v for k, v in counts.items() if k not in ("D-frames", "real-undecodable", "real-dup-skipped"))
    if counts.get("real-undecodable"):
        print("xcheck: %d real-file frames canmatrix could not decode (not compared)" % counts["real-undecodable"])
    print("xcheck: seed %d, %d DBC files: %d encode (E), %d raw-insert (R), %d message-encode (M), "
          "%d frames decoded (%d signal decodes): %d cases" % (
              args.seed, args.files, counts["E"], counts["R"], counts["M"], counts["D-frames"],
              counts["D-signals"], n_cases))
    print("xcheck: signals: " + ", ".join("%s %d" % kv for kv in feats.items()))
    if failures:
        shown = [f for f in failures if f]
        print("xcheck: %d MISMATCHES (first %d):" % (len(failures), len(shown)))
        for f in shown:
            print("  " + f)
        return 1
    print("xcheck: all cases agree with canmatrix")
    return 0


if __name__ == "__main__":
    sys.exit(main())
