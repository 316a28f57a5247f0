#!/usr/bin/python3
"""airbrake pedal against the bench's generator bench/pedal.py: for every
pedal profile bench/run.sh makes, the candump log of `airbrake pedal`
must be byte-identical to pedal.py's (time, ID, data: travel, counter,
checksum).

pedal.py's segment grammar (hold/ramp, frame k = the level at the end of
its 10 ms) is translated here into the one --pedal grammar: a csv: profile
through the frame values (a ramp over n frames that starts at frame k0 is a
line from ((k0-1) P, start) to ((k0+n-1) P, level)). The bench's main
application is also given in the grammar's own words (ramp:at=...,hold=,
release=) and must give the same log.

Usage: pedal_vs_bench.py AIRBRAKE SOURCE_DIR
"""
import os
import re
import subprocess
import sys
import tempfile

P = 0.010


def to_points(spec):
    pts, k, level = [], 0, 0.0
    for part in spec.split("/"):
        kind, _, args = part.partition(":")
        kv = {a.split("=")[0]: float(a.split("=")[1]) for a in args.split(",") if a}
        if kind == "hold":
            n = int(round(kv["time"] / P))
            level = kv["level"]
            pts += [(k * P, level), ((k + n - 1) * P, level)]
            k += n
        elif kind == "ramp":
            n = max(1, int(round(kv["time"] / P)))
            if not pts:
                pts.append(((k - 1) * P, level))
            pts += [((k - 1) * P, level), ((k + n - 1) * P, kv["to"])]
            level = kv["to"]
            k += n
        else:
            return None, k  # bad_checksum: frames the grammar does not make on purpose
    return pts, k


def main():
    airbrake, src = sys.argv[1], sys.argv[2]
    run_sh = open(os.path.join(src, "bench/run.sh")).read()
    profiles = re.findall(r"\$P '([^']+)'", run_sh)
    if len(profiles) < 5:
        sys.exit("pedal_vs_bench: found only %d profiles in bench/run.sh" % len(profiles))
    tmp = tempfile.mkdtemp()
    bad, compared = [], 0
    cases = [(p, None) for p in profiles]
    cases.append((profiles[0], "ramp:at=0.49,time=0.2,level=100,hold=2,release=0.3"))
    for prof, spec in cases:
        pts, frames = to_points(prof)
        if pts is None:
            print("skipped (bad_checksum frames are not a pedal profile): %s" % prof)
            continue
        ref = os.path.join(tmp, "ref.log")
        subprocess.run(["python3", os.path.join(src, "bench/pedal.py"), prof, "--log", ref], check=True,
                       capture_output=True)
        if spec is None:
            csv = os.path.join(tmp, "p.csv")
            with open(csv, "w") as f:
                f.write("t_s,pedal_pct\n" + "".join("%.6f,%.10g\n" % pt for pt in pts))
            spec = "csv:" + csv
        ours = os.path.join(tmp, "ours.log")
        p = subprocess.run([airbrake, "pedal", "--pedal", spec, "--duration", "%.3f" % (frames * P), "--out", ours],
                           capture_output=True, text=True)
        if p.returncode != 0:
            bad.append("%s: airbrake pedal failed: %s" % (prof, p.stderr))
            continue
        a, b = open(ours).read().splitlines(), open(ref).read().splitlines()
        diff = [i for i, (x, y) in enumerate(zip(a, b)) if x != y]
        if len(a) != len(b) or diff:
            bad.append("%s (%s): %d vs %d frames, %d differ%s" % (prof, spec[:40], len(a), len(b), len(diff),
                       ("; first: %s | %s" % (a[diff[0]], b[diff[0]])) if diff else ""))
        compared += len(b)
        print("same %4d frames: %s%s" % (len(b), prof, "" if spec.startswith("csv:") else "  as  " + spec))
    for x in bad:
        print("MISMATCH", x)
    print("pedal_vs_bench: %d profiles, %d frames compared" % (len(cases), compared))
    return 1 if bad or compared == 0 else 0


if __name__ == "__main__":
    sys.exit(main())
