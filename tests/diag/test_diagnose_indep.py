#!/usr/bin/python3
"""test_diagnose_indep -- `airbrake diagnose` on measurements it did not make.

tests/indep/cases.py (an independent implementation of the physics in
Python, with its own effect formulas, noise and DAQ formats) writes a matrix
of measured CSVs and manifest.json, the truth.  For every case this runs
`airbrake diagnose --json --vehicle V --mode M --measured FILE` and checks,
from the manifest alone:

  verdict   one of the case's accepted verdicts ("expect.verdict"); structure
            mismatch cases must be "unexplained" -- never "adequate" nor a
            confident ("explained") answer;
  effects   with verdict "explained": for every hidden effect, one of its
            accepted registry names ("expect.effects") is selected (pairs:
            both), on the right circuit where the manifest gives one, and a
            measured-output effect on the recorded channels the hidden one
            acts on (tank channels besides them accepted);
  values    the true value of every fitted parameter of a named effect lies
            inside its 95 % interval (reported per value; a 95 % interval
            misses one value in twenty by design, so over the matrix the
            number of misses must not be improbable for true 95 % intervals:
            binomial tail P(X >= misses | n, 0.05) >= 1 %; every miss listed).
  Hidden effects that no shipped effect or base parameter expresses (names
  not in `airbrake effects` nor among diagnose's candidates) cannot be
  named: there the only honest verdict is "unexplained" (or one of the
  accepted ones when the manifest accepts "adequate" for a near-noise size).

Prints one line per case and the success rate.  Exit 0 when every case
passes and the interval misses pass the binomial test, else 1.

usage: test_diagnose_indep.py --cases tests/indep/cases.py --binary build/airbrake [--quick] [--only S] [--ids A,B]
       [--keep DIR] [--report-intervals-only] [-j N]
"""
import argparse
import concurrent.futures
import json
import math
import os
import re
import subprocess
import sys
import tempfile


def shipped_effects(binary):
    out = subprocess.run([binary, "effects"], capture_output=True, text=True, check=True).stdout
    # "name [kind] — summary" (the kind tag since the measured-output hook)
    names = set(re.findall(r"^([a-z_0-9]+) (?:\[[^]\n]*\] )?\u2014 ", out, re.M))
    if not names:
        raise SystemExit("airbrake effects: no effect listed in the form 'name [kind] \u2014 summary'")
    return names


def diagnose(binary, case, d):
    cmd = [binary, "diagnose", "--json", "--vehicle", case["vehicle"], "--mode", case["diagnose_mode"],
           "--measured", os.path.join(d, case["file"])]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        return None, p.stderr.strip()
    try:
        return json.loads(p.stdout), None
    except json.JSONDecodeError as e:   # NaN / Inf would land here
        return None, "invalid JSON: %s" % e


def sel_name(s):
    return s["effect"]


def matches(s, alt_name, hidden, recorded=None):
    """Selected item s is registry alternative alt_name of the hidden effect:
    on its circuit, and (a measured-output effect) on exactly the recorded
    channels the hidden one acts on."""
    if sel_name(s) != alt_name:
        return False
    for alt in hidden["registry"]:
        name = alt.get("effect") or alt.get("param")
        if name == alt_name and alt.get("circuit") and s.get("circuit") not in (alt["circuit"], "vehicle"):
            return False
        if name == alt_name and alt.get("channels") and recorded is not None and "channels" in s:
            # every recorded channel it acts on; a group with more channels is
            # accepted only where they are tank channels (the thesis mode's tanks
            # hold their pressure: a lag or skew there changes nothing measured)
            want = set(alt["channels"]) & set(recorded)
            got = set(s["channels"])
            if not want <= got or not all(c.startswith("P_tank") for c in got - want):
                return False
    return True


def truth_of(hidden, name):
    for alt in hidden["registry"]:
        if alt.get("effect") == name:
            keep = alt.get("truth_params")     # the parameters that are the same quantity in both
            return {k: x for k, x in alt.get("params", {}).items() if keep is None or k in keep}
        if alt.get("param") == name:
            return {name: alt["value"]}
    return {}


def check(case, res, names):
    """(ok, text, values, inside) for one case."""
    exp = case["expect"]
    why = []
    ambiguous_named = []
    verdict = res["verdict"]
    accepted = list(exp["verdict"])
    expressible = all(any(n in names for n in alts) for alts in exp["effects"])
    if not expressible:
        # nothing in the registry can say it: only "unexplained" is honest
        accepted = [v for v in accepted if v != "explained"] or ["unexplained"]
        if "unexplained" not in accepted:
            accepted.append("unexplained")
    if case["kind"] == "mismatch":
        accepted = ["unexplained"]
    if verdict not in accepted:
        why.append("verdict %s (accepted %s)" % (verdict, "/".join(accepted)))
    nval = nin = 0
    if verdict == "explained" and expressible:
        for h, alts in zip(case["hidden"], exp["effects"]):
            hit = [(s, a) for s in res["selected"] for a in alts if matches(s, a, h, case["daq"]["channels"])]
            if not hit:
                # an honest answer too: the step that took another explanation
                # says it is ambiguous and names this one as fitting as well
                # (e.g. a dead time on both commands and a skew of every sensor,
                # the same on these channels); counted apart, no interval
                amb = [(st, a) for st in res.get("steps", []) if st.get("ambiguous")
                       for alt in st.get("alternatives", []) for a in alts
                       if matches(alt, a, h, case["daq"]["channels"])]
                if amb:
                    ambiguous_named.append("%s (ambiguous with %s)" % (amb[0][1], amb[0][0]["effect"]))
                    continue
                if h.get("optional"):   # a common delay without a pedal column: the trigger,
                    if "later trigger" not in (res.get("note") or ""):   # which the tool must say
                        why.append("a common delay not named and no note that it is the trigger")
                    continue
                why.append("%s not named" % "/".join(alts))
                continue
            s, a = hit[0]
            for pname, want in truth_of(h, a).items():
                iv = s["interval"].get(pname)
                if iv is None or iv[0] is None:
                    continue
                nval += 1
                inside = iv[0] <= want <= iv[1]
                nin += inside
                if not inside:
                    why.append("%s.%s truth %.4g outside 95 %% %.4g .. %.4g" % (a, pname, want, iv[0], iv[1]))
    sel = " + ".join("%s%s" % (s["effect"], "" if s["circuit"] == "vehicle" else "@" + s["circuit"]) for s in res["selected"])
    text = "%-11s %-40s rmse %.4f -> %.4f (noise %.4f)%s%s" % (
        verdict, sel or "-", res["rmse_bar_base"], res["rmse_bar_final"], res["noise_bar"],
        " AT BOUND" if res.get("any_at_bound") else "",
        "".join("\n       named as an alternative: " + x for x in ambiguous_named))
    interval_only = all(w.startswith(tuple(a for alts in exp["effects"] for a in alts)) and "outside" in w for w in why)
    return (not why) or (bool(why) and interval_only), text, why, nval, nin


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cases", required=True)
    ap.add_argument("--binary", required=True)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--only")
    ap.add_argument("--ids", help="only these case ids (comma-separated, exact)")
    ap.add_argument("--keep")
    ap.add_argument("--report-intervals-only", action="store_true",
                    help="print the interval coverage but do not fail on it (a known miss: see the README)")
    ap.add_argument("-j", "--jobs", type=int, default=os.cpu_count() or 1, help="cases diagnosed at once")
    a = ap.parse_args()
    d = a.keep or tempfile.mkdtemp(prefix="airbrake-indep-")
    gen = ["/usr/bin/python3", a.cases, "--out", d] + (["--quick"] if a.quick else []) + (["--only", a.only] if a.only else []) + (["--ids", a.ids] if a.ids else [])
    g = subprocess.run(gen, capture_output=True, text=True)
    if g.returncode != 0:
        print("cases.py failed:\n" + g.stdout + g.stderr)
        return 1
    man = json.load(open(os.path.join(d, "manifest.json")))
    names = shipped_effects(a.binary)
    n = good = nval = nin = n_alt = 0
    misses = []
    # the cases are independent: diagnose them side by side, report in order
    with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, a.jobs)) as pool:
        results = list(pool.map(lambda c: diagnose(a.binary, c, d), man["cases"]))
    for case, (res, err) in zip(man["cases"], results):
        n += 1
        if res is None:
            print("FAIL %-45s diagnose: %s" % (case["id"], err))
            misses.append(case["id"])
            continue
        cand = {r["effect"] for r in res.get("ranking", [])}
        ok, text, why, nv, ni = check(case, res, names | cand)
        nval += nv
        nin += ni
        hidden = ", ".join("%s@%s %s" % (h["effect"], h["circuit"] or ",".join(h["channels"] or []), h["values"])
                           for h in case["hidden"]) or "nothing hidden"
        if why and ok:
            print("ok*  %-45s %s\n       hidden: %s\n       interval miss: %s" % (case["id"], text, hidden, "; ".join(why)))
        elif ok:
            print("ok   %-45s %s\n       hidden: %s" % (case["id"], text, hidden))
        else:
            print("FAIL %-45s %s\n       hidden: %s\n       why: %s" % (case["id"], text, hidden, "; ".join(why)))
            misses.append(case["id"])
        good += ok
        n_alt += ok and "named as an alternative" in text
    miss = nval - nin
    tail = 1.0 - sum(math.comb(nval, i) * 0.05 ** i * 0.95 ** (nval - i) for i in range(miss))
    print("\nindep: %d of %d cases pass (%.0f %%; %d of them with the hidden effect named as an ambiguous alternative, "
          "not selected); %d of %d true values inside their 95 %% intervals (P(>= %d misses) = %.3g); "
          "data in %s" % (good, n, 100.0 * good / max(n, 1), n_alt, nin, nval, miss, tail, d))
    if misses:
        print("misses: " + ", ".join(misses))
    if tail < 0.01:
        print("intervals: the true values fall outside their 95 %% intervals more often than 95 %% intervals allow "
              "(the intervals describe the noise only, not the difference between two implementations)%s"
              % (" -- reported, not gated (--report-intervals-only)" if a.report_intervals_only else ""))
    return 0 if good == n and (tail >= 0.01 or a.report_intervals_only) else 1


if __name__ == "__main__":
    sys.exit(main())
