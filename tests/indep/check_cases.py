#!/usr/bin/python3
"""check_cases.py -- do `airbrake compare` and the independent data agree?

  /usr/bin/python3 tests/indep/check_cases.py [--binary build/airbrake] [--quick] [--dir DIR]

Generates the matrix (cases.py) into DIR (default: a temporary folder) and
runs `airbrake compare --json` on every file, in the mode the data were made
in, without and (where the effect ships) with the hidden effects at their
TRUE values.  Asserts (exit 1 otherwise):
  - every file is read, with the channels the DAQ recorded;
  - the noise estimate is within 25 % of the noise the DAQ added;
  - with nothing hidden, the model's RMSE is within 1.2x the added noise
    (the two implementations agree to the noise: the structural floor is
    about 1-2.4 mbar, brake.py --compare-binary).
Prints, for information (not asserted: the effects' formulas differ on
purpose), the RMSE with the true values of the shipped effects, as a multiple
of the noise: how well OUR effect expresses the independent physics.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, HERE)
import cases  # noqa: E402


def compare(binary, c, path, effects=()):
    cmd = [binary, "compare", "--vehicle", c["vehicle"], "--mode", c["mode"], "--measured", path, "--json"]
    for e in effects:
        cmd += ["--effect", e]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)}: exit {r.returncode}: {r.stderr.strip()}")
    return json.loads(r.stdout)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--binary", default=os.path.join(ROOT, "build", "airbrake"))
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--dir")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as td:
        d = a.dir or td
        args = ["--out", d] + (["--quick"] if a.quick else [])
        with open(os.devnull, "w") as null:
            old = sys.stdout
            sys.stdout = null
            try:
                rc = cases.main(args)
            finally:
                sys.stdout = old
        if rc:
            return rc
        man = json.load(open(os.path.join(d, "manifest.json")))
        fails = []
        print(f"{'case':48s} {'ch':>2s} {'noise':>6s} {'est':>6s} {'base/n':>7s} {'true/n':>7s}  true effects")
        for c in man["cases"]:
            path = os.path.join(d, c["file"])
            j = compare(a.binary, c, path)
            chans = j["model"]["channels"]
            n = c["noise_bar"]
            base = j["model"]["rmse_bar"]
            est = j["noise_bar"]
            specs = [h["cli"] for h in c["hidden"] if h["cli"]]
            true = None
            if specs and len(specs) == len(c["hidden"]):
                try:
                    true = compare(a.binary, c, path, specs)["with_effects"]["rmse_bar"]
                except RuntimeError as err:      # e.g. a true value outside the shipped range
                    print(f"{c['id']}: {err}")
            if sorted(chans) != sorted(c["daq"]["channels"]):
                fails.append(f"{c['id']}: channels {sorted(chans)} != {sorted(c['daq']['channels'])}")
            if abs(est / n - 1.0) > 0.25:
                fails.append(f"{c['id']}: noise estimate {est:.4f} bar, added {n:.4f}")
            if c["kind"] == "none" and base > 1.2 * n:
                fails.append(f"{c['id']}: nothing hidden, RMSE {base:.4f} bar > 1.2 x noise {n:.4f}")
            ts = f"{true / n:7.2f}" if true is not None else "      -"
            print(f"{c['id']:48s} {len(chans):2d} {n:6.3f} {est:6.3f} {base / n:7.2f} {ts}  {' '.join(specs)}")
        for f in fails:
            print("FAIL", f)
        print(f"{len(man['cases'])} cases, {len(fails)} failures")
        return 1 if fails else 0


if __name__ == "__main__":
    sys.exit(main())
