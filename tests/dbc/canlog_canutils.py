#!/usr/bin/python3
"""Our candump log reader/writer against can-utils (Debian 2020.11):

 1. tests/dbc/data/sample.log (every frame kind) read and written by us is
    byte-identical.
 2. sample.log -> log2asc -> asc2log: the log that can-utils' own writer
    (lib.c fprint_canframe via asc2log) produces is read and written by us
    byte-identically (timestamps, " R" direction, RTR length, FD flags, error
    frames as asc2log writes them).
 3. N seeded random frames written by us are parsed by can-utils' log2long;
    ID, length, data, RTR and error-frame marks must match what we wrote.

Usage: canlog_canutils.py CANLOG_TOOL SAMPLE_LOG [--seed S] [--frames N]
"""
import argparse
import os
import re
import subprocess
import sys
import tempfile


def run(cmd, **kw):
    p = subprocess.run(cmd, capture_output=True, **kw)
    if p.returncode != 0:
        sys.exit("canlog: %s failed (%d): %s" % (" ".join(cmd), p.returncode, p.stderr.decode(errors="replace")))
    return p.stdout


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("tool")
    ap.add_argument("sample")
    ap.add_argument("--seed", type=int, default=4)
    ap.add_argument("--frames", type=int, default=3000)
    a = ap.parse_args()
    fails = 0
    with tempfile.TemporaryDirectory() as tmp:
        # 1
        orig = open(a.sample, "rb").read()
        ours = run([a.tool, "cat", a.sample])
        if ours != orig:
            print("canlog: round trip of %s differs:\n%s\n--- vs ---\n%s" % (a.sample, orig.decode(), ours.decode()))
            fails += 1
        else:
            print("canlog: %s: %d lines read and written byte-identically" % (a.sample, orig.count(b"\n")))
        # 2
        asc = os.path.join(tmp, "s.asc")
        back = os.path.join(tmp, "back.log")
        ifaces = sorted({l.split()[1] for l in orig.decode().splitlines()})
        env = dict(os.environ, LC_ALL="C")
        run(["log2asc", "-I", a.sample, "-O", asc] + ifaces, env=env)
        run(["asc2log", "-I", asc, "-O", back], env=env)
        cu = open(back, "rb").read()
        ours = run([a.tool, "cat", back])
        if ours != cu or cu.count(b"\n") < 10:
            print("canlog: asc2log output not reproduced:\n%s\n--- ours ---\n%s" % (cu.decode(), ours.decode()))
            fails += 1
        else:
            print("canlog: asc2log (can-utils writer): %d lines reproduced byte-identically" % cu.count(b"\n"))
        # 3
        truth = os.path.join(tmp, "truth.txt")
        log = os.path.join(tmp, "gen.log")
        with open(log, "wb") as fh:
            fh.write(run([a.tool, "gen", str(a.seed), str(a.frames), truth]))
        longf = run(["log2long"], stdin=open(log, "rb"), env=env).decode().splitlines()
        want = open(truth).read().splitlines()
        lines = open(log).read().splitlines()
        if len(longf) != len(want):
            print("canlog: log2long printed %d lines for %d frames" % (len(longf), len(want)))
            fails += 1
        pat = re.compile(r"^\((\d+\.\d{6})\)\s+(\S+)\s+([0-9A-F]+)\s+\[(\d+)\]\s*(.*)$")
        n_ok = 0
        for i, (lg, tr, src) in enumerate(zip(longf, want, lines)):
            m = pat.match(lg)
            cid, ln, fd, flags, data = tr.split()
            cid = int(cid, 16)
            exp_ts = src[1:src.index(")")]
            if not m:
                print("canlog: log2long line %d not understood: %r" % (i + 1, lg))
                fails += 1
                continue
            ts, ifn, lid, llen, rest = m.groups()
            ok = ts == exp_ts and ifn == src.split()[1] and int(llen) == int(ln)
            if cid & 0x20000000:
                ok = ok and int(lid, 16) == cid & 0x3FFFFFFF and "ERRORFRAME" in rest
            elif cid & 0x80000000:
                ok = ok and len(lid) == 8 and int(lid, 16) == cid & 0x1FFFFFFF
            else:
                ok = ok and len(lid) == 3 and int(lid, 16) == cid & 0x7FF
            if cid & 0x40000000:
                ok = ok and rest.startswith("remote request")
            else:
                got = "".join(re.findall(r"\b[0-9A-F]{2}\b", rest.split("'")[0].replace("ERRORFRAME", "")))
                ok = ok and got == ("" if data == "-" else data)
            if ok:
                n_ok += 1
            else:
                fails += 1
                if fails < 10:
                    print("canlog: frame %d: we wrote %r (truth %s), log2long read %r" % (i + 1, src, tr, lg))
        print("canlog: %d/%d random frames written by us read back identically by log2long (seed %d)" % (
            n_ok, len(want), a.seed))
    return 1 if fails else 0


if __name__ == "__main__":
    sys.exit(main())
