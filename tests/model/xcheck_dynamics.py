#!/usr/bin/env python3
"""xcheck_dynamics — the vehicle layer (model/dynamics.h) against an
independent integration of the same physics with scipy (LSODA, rtol 1e-9).

`airbrake stop --csv` gives the brake torque of every wheel over time (from
the pneumatic model); this script reads the vehicle's [vehicle_dynamics] and
[road] sections from its INI file itself, integrates body and wheels from
those torques (load transfer solved exactly, not lagged; no sub-steps), and
compares the speed crossings the R13 figures use (0.8 v0, 0.1 v0): their
times and distances, and the MFDD.  The two share nothing but the equations.
"""
import argparse, configparser, csv, math, subprocess, sys
import numpy as np
from scipy.integrate import solve_ivp

G = 9.80665
V_EPS = 0.5
BURCKHARDT = {"dry": (1.2801, 23.990, 0.52), "wet": (0.857, 33.822, 0.347),
              "snow": (0.1946, 94.129, 0.0646), "ice": (0.05, 306.39, 0.0)}
UNITS = {"kg": 1, "m": 1, "mm": 1e-3, "cm": 1e-2, "kg*m2": 1, "%": 1e-2, "ms": 1e-3, "s": 1, "": 1}


def qty(text):
    text = text.split(";")[0].strip()
    num, _, unit = text.partition(" ")
    return float(num) * UNITS[unit.strip()]


def load(path, seen=0):
    cp = configparser.ConfigParser(inline_comment_prefixes=(";",), comment_prefixes=("#", ";"), interpolation=None)
    cp.read(path)
    par = {}
    if cp.has_option("vehicle", "base"):
        par = load(path.rsplit("/", 1)[0] + "/" + cp.get("vehicle", "base") + ".ini", seen + 1)
    for sec in ("vehicle_dynamics", "road"):
        if cp.has_section(sec):
            for k, v in cp.items(sec):
                par[k] = v.split(";")[0].strip() if k.startswith("surface") else qty(v)
    return par


def mu(c, lam):
    l = min(abs(lam), 1.0)
    return math.copysign(c[0] * (1 - math.exp(-c[1] * l)) - c[2] * l, lam)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("airbrake")
    ap.add_argument("--vehicle", required=True)
    ap.add_argument("--vehicles-dir", required=True)
    # the layer holds each 1 ms torque sample over the step, scipy interpolates: ~0.5 ms, 5e-4 here
    ap.add_argument("--tol", type=float, default=1e-3)
    a = ap.parse_args()
    out = subprocess.run([a.airbrake, "stop", "--vehicle", a.vehicle, "--csv", "-"], capture_output=True, text=True)
    if out.returncode not in (0, 1):
        sys.exit("airbrake stop failed: " + out.stderr)
    rows = list(csv.DictReader(out.stdout.splitlines()))
    t = np.array([float(r["t_s"]) for r in rows])
    T = np.array([[float(r["T_%s_Nm" % w]) for w in ("fl", "fr", "rl", "rr")] for r in rows])
    v_ab = np.array([float(r["v_kmh"]) for r in rows]) / 3.6
    s_ab = np.array([float(r["s_m"]) for r in rows])
    p = load("%s/%s.ini" % (a.vehicles_dir, a.vehicle))
    m, h, L, acg, r = p["mass"], p["cog_height"], p["wheelbase"], p["cog_to_front"], p["wheel_radius"]
    J = [p["wheel_inertia_front"]] * 2 + [p["wheel_inertia_rear"]] * 2
    th = math.atan(p["grade"])
    k = p["truck_scale"]
    coef = [[c * (k if i != 1 else 1) for i, c in enumerate(BURCKHARDT[p[s]])] for s in
            ("surface_left", "surface_right", "surface_left", "surface_right")]
    W = m * G * math.cos(th)
    f_roll = p["rolling_resistance"] * W
    v0 = v_ab[0]

    def rhs(tt, y):
        v, s = y[0], y[1]
        om = y[2:]
        Ti = np.array([np.interp(tt, t, T[:, i]) for i in range(4)])
        lam = [(v - om[i] * r) / max(v, V_EPS) for i in range(4)]
        mus = [mu(coef[i], lam[i]) for i in range(4)]
        # N_f = (W (L - a) + h (F_roll + sum mu_i N_i)) / L, each side half: solved exactly
        mf, mr = (mus[0] + mus[1]) / 2, (mus[2] + mus[3]) / 2
        # N_f L = W (L-a) + h (F_roll + mf N_f + mr (W - N_f))
        nf = (W * (L - acg) + h * (f_roll + mr * W)) / (L - h * (mf - mr))
        n = [nf / 2, nf / 2, (W - nf) / 2, (W - nf) / 2]
        F = [mus[i] * n[i] for i in range(4)]
        dv = -(sum(F) + f_roll + m * G * math.sin(th)) / m
        dom = [(F[i] * r - (Ti[i] if om[i] > 0 else 0.0)) / J[i] for i in range(4)]
        return [dv, v] + dom

    def stop(tt, y):
        return y[0] - 0.05 * v0
    stop.terminal = True
    sol = solve_ivp(rhs, (0, t[-1]), [v0, 0.0] + [v0 / r] * 4, method="LSODA", rtol=1e-9, atol=1e-9,
                    max_step=1e-3, events=stop, dense_output=True)
    tt = np.linspace(0, sol.t[-1], 200001)
    y = sol.sol(tt)

    def crossing(tv, vv, sv, level):
        i = int(np.argmax(vv <= level))
        f = (vv[i - 1] - level) / (vv[i - 1] - vv[i])
        return tv[i - 1] + f * (tv[i] - tv[i - 1]), sv[i - 1] + f * (sv[i] - sv[i - 1])
    bad = 0
    res = {}
    for name, tv, vv, sv in (("airbrake", t, v_ab, s_ab), ("scipy", tt, y[0], y[1])):
        tb, sb = crossing(tv, vv, sv, 0.8 * v0)
        te, se = crossing(tv, vv, sv, 0.1 * v0)
        res[name] = (tb, sb, te, se, ((0.8 * v0) ** 2 - (0.1 * v0) ** 2) / (2 * (se - sb)))
    labels = ("t(0.8 v0) s", "s(0.8 v0) m", "t(0.1 v0) s", "s(0.1 v0) m", "MFDD m/s2")
    for i, lab in enumerate(labels):
        x, ref = res["airbrake"][i], res["scipy"][i]
        rel = abs(x - ref) / abs(ref)
        ok = rel <= a.tol
        bad += not ok
        print("%-12s airbrake %10.4f  scipy %10.4f  rel %.2e %s" % (lab, x, ref, rel, "ok" if ok else "FAIL"))
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
