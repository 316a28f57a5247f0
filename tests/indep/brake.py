#!/usr/bin/python3
"""brake.py -- a second, independent implementation of the air-brake physics.

Written from the physics, not from the C code: the thesis (Guleryuz 2017,
chapter 2, eqs. 2.1-2.28; Tables 5.1/5.3/5.5), docs/thesis-notes.md
(the reading that reproduces the thesis's tables), README.md, the comments of
model/model.h and model/effect.h, and the parameter values of vehicles/*.ini.
Its own integrator: scipy's solve_ivp (RK45) with located events for every
switching (valve switch, seat, hard stop), segment by segment.

Its purpose is making test measurements for `airbrake diagnose`: data from a
structure that shares only the physics with the C model.

Modes
  thesis    the thesis's own convention (thesis-notes.md): pressure states
            start at 0 and are read as gauge, the orifice laws and the chamber
            force (P - P_atm) A treat them as absolute; relay force P_rv A_rv;
            the upstream pressure is the constant Boyle pressure P_st
            (eq. 2.26); the FBV opens as a step of its area at
            fbv.actuation_time; the front orifice is open only while
            P_rv > P_FBV; the relay orifice only while P_rv > P_th_rv; the
            orifice flow is shared by the chambers of an axle.
  physical  see physical.py (absolute pressures, draining tanks, graduating
            FBV, balanced relay valve, exhausts).

Hidden effects (class Effects, SI, per circuit where it says so), formulas
of this file, not of model/effects/*.c:
  dead_time_s[c]      pure dead time of the valve command of circuit c:
                      the valve sees command(t - d) (a delay, not a lag).
  relay_opening_pa    absolute relay opening pressure (thesis: replaces
                      P_th_rv, earlier or later; physical: the crack).
  leak_cda_m2[c]      an orifice C_d A to atmosphere from every chamber of c
                      (eqs. 2.10-2.13 with P_atm downstream; the thesis
                      convention reads states as absolute there, so
                      atmosphere is P_atm in state units, and air leaks
                      out only while P > P_atm: below it the 0-based state
                      is the convention's "at rest").
  extra_stroke_m[c]   worn linings: x_max += s; the chamber volume at the
                      stop grows by A_b s (V_max in the Boyle balance too).
  extra_volume_m3[c]  extra delivery-line volume of circuit c, shared by its
                      chambers (V += V_x / n) and in the Boyle balance.
  pipe[c]             a pipe (length L, inner diameter D, Darcy friction
                      factor f) between the valve and the chambers of c:
                      half its volume at the valve port, half with the
                      chambers, and isothermal compressible pipe flow
                        w = A_p sqrt(D (P1^2 - P2^2) / (f L R T))   (turbulent)
                        w = A_p D^2 (P1^2 - P2^2) / (64 mu L R T)   (laminar)
                      whichever is smaller (f_Darcy = max(64/Re, f)), never
                      choking; the valve port reads the valve-side node.
  polytropic_n[c]     n in eqs. 2.17/2.18/2.23 for the nodes of c.
Measurement chain and DAQ: daq.py.

Run `/usr/bin/python3 tests/indep/brake.py --selfcheck` for the comparison
with the thesis's published numbers, `--compare-binary` for the difference to
`./build/airbrake sim --mode thesis`.
"""
import math
import os
import re
import sys
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))

MU_AIR = 1.85e-5          # Pa s, dynamic viscosity of air at 25 C (textbook value)
GAMMA = 1.4               # thesis section 2.2.1.1

# --------------------------------------------------------------------------
# vehicle files (INI with units), read on their own terms

_UNITS = {
    "": 1.0, "-": 1.0, "pcs": 1.0,
    "pa": 1.0, "kpa": 1e3, "mpa": 1e6, "bar": 1e5, "mbar": 1e2, "psi": 6894.757,
    "m": 1.0, "mm": 1e-3, "cm": 1e-2,
    "m2": 1.0, "mm2": 1e-6, "cm2": 1e-4,
    "m3": 1.0, "l": 1e-3, "cm3": 1e-6,
    "kg": 1.0, "g": 1e-3, "n": 1.0, "s": 1.0, "ms": 1e-3,
    "n*s/m": 1.0, "n/m": 1.0, "g/s": 1e-3, "kg/s": 1.0, "k": 1.0,
    "j/(kg*k)": 1.0, "%": 0.01,
}


def _quantity(text, where):
    m = re.match(r"^\s*([-+0-9.eE]+)\s*(\S*)\s*$", text)
    if not m:
        raise ValueError(f"{where}: cannot read a quantity from '{text}'")
    unit = m.group(2).lower()
    if unit not in _UNITS:
        raise ValueError(f"{where}: unknown unit '{m.group(2)}'")
    return float(m.group(1)) * _UNITS[unit]


def read_ini_own(path):
    """{section: {key: (value-string, "file:line")}} of one file alone (no `base =`)."""
    secs = {}
    cur = None
    with open(path, encoding="utf-8") as fh:
        for ln, raw in enumerate(fh, 1):
            line = raw.split(";", 1)[0].strip()
            if not line or line.startswith("#"):
                continue
            if line.startswith("["):
                cur = line.strip("[]").strip()
                secs.setdefault(cur, {})
                continue
            k, v = (s.strip() for s in line.split("=", 1))
            secs[cur][k] = (v, f"{path}:{ln}")
    return secs


def _base_path(path, secs):
    """The file `base =` names, or None."""
    base = secs.get("vehicle", {}).get("base")
    if not base:
        return None
    b = base[0] if base[0].endswith(".ini") else base[0] + ".ini"
    return os.path.join(os.path.dirname(path), b)


def read_ini(path):
    """{section: {key: value-string}}, following `base =` (a list of changes)."""
    secs = read_ini_own(path)
    bpath = _base_path(path, secs)
    if bpath:
        full = read_ini(bpath)
        for s, kv in secs.items():
            full.setdefault(s, {}).update(kv)
        return full
    return secs


def load_vehicle(name):
    """Vehicle parameters in SI from vehicles/NAME.ini (or a path)."""
    path = name if os.path.exists(name) else os.path.join(ROOT, "vehicles", name + ".ini")
    s = read_ini(path)

    def q(sec, key, default=None):
        if key not in s.get(sec, {}):
            if default is None:
                raise KeyError(f"{path}: [{sec}] {key} missing")
            return default
        v, where = s[sec][key]
        return _quantity(v, where)

    def chamber(sec):
        return dict(count=q(sec, "count"), m=q(sec, "mass"), b=q(sec, "damping"), k=q(sec, "spring_rate"),
                    fpl=q(sec, "preload"), fload=q(sec, "load"), area=q(sec, "area"),
                    xmax=q(sec, "stroke_max"), v0=q(sec, "volume0"), vmax=q(sec, "volume_max"))

    pipes = []
    for p in ("d8x1", "d10x1", "d12x1_5", "hose_1_2in"):
        pipes.append((q("pipes", p + "_diameter"), q("pipes", p + "_length")))
    def line(sec):
        """A delivery line (physical mode, README "Delivery lines"); None if the file has none."""
        if sec not in s:
            return None
        return dict(d=q(sec, "diameter"), L=q(sec, "length"), count=q(sec, "count", 1.0),
                    k=q(sec, "k_minor", 0.0), segments=int(q(sec, "segments", 1.0)))

    # the base-most vehicle file (`base =` followed to its end)
    bp = path
    while True:
        nxt = _base_path(bp, read_ini_own(bp))
        if not nxt:
            break
        bp = nxt
    root = os.path.splitext(os.path.basename(bp))[0]
    veh = dict(
        name=s["vehicle"]["name"][0], root=root,
        lines={c: line(c + "_line") for c in ("front", "rear", "control")},
        p_supply=q("supply", "pressure"), v_tank_f=q("supply", "tank_volume_front"),
        v_tank_r=q("supply", "tank_volume_rear"),
        front=chamber("front_chamber"), rear=chamber("rear_chamber"),
        fbv=dict(area=q("fbv", "orifice_area"), cd=q("fbv", "discharge_coeff"),
                 pred=q("fbv", "predominance"), t_act=q("fbv", "actuation_time"),
                 exh_area=q("fbv", "exhaust_area", 30e-6), band=q("fbv", "band", 0.3e5),
                 inlet_area=q("fbv", "inlet_area", 0.0), port_volume=q("fbv", "port_volume", 0.0)),
        relay=dict(m=q("relay", "mass"), b=q("relay", "damping"), k=q("relay", "spring_rate"),
                   fpl=q("relay", "preload"), xmax=q("relay", "stroke_max"), area=q("relay", "piston_area"),
                   v0=q("relay", "volume0"), orifice=q("relay", "orifice_area"), cd=q("relay", "discharge_coeff"),
                   threshold=q("relay", "threshold"), crack=q("relay", "crack", 0.1e5),
                   exh_area=q("relay", "exhaust_area", 56e-6), band=q("relay", "band", 0.3e5),
                   inlet_area=q("relay", "inlet_area", 0.0), port_volume=q("relay", "port_volume", 0.0)),
        control_line=(q("control_line", "diameter"), q("control_line", "length")),
        pipes=pipes, front_share=q("pipes", "front_share", 0.5),
        p_atm=q("ambient", "pressure", 1.0133e5), T=q("ambient", "temperature", 298.0),
        R=q("gas", "gas_constant", 287.0),
    )
    return veh


def tube_volume(d, length):
    return math.pi * d * d / 4.0 * length


# --------------------------------------------------------------------------
# effects

CIRCUITS = ("front", "rear")


def _zero():
    return {"front": 0.0, "rear": 0.0}


@dataclass
class Effects:
    dead_time_s: dict = field(default_factory=_zero)
    relay_opening_pa: float = None          # None: the vehicle's own
    leak_cda_m2: dict = field(default_factory=_zero)
    extra_stroke_m: dict = field(default_factory=_zero)
    extra_volume_m3: dict = field(default_factory=_zero)
    pipe: dict = field(default_factory=lambda: {"front": None, "rear": None})   # (L, D, f)
    polytropic_n: dict = field(default_factory=lambda: {"front": 1.0, "rear": 1.0})


# --------------------------------------------------------------------------
# gas: compressible sharp-edged orifice, eqs. 2.10-2.16

class Gas:
    def __init__(self, R, T, gamma=GAMMA):
        self.R, self.T, self.g = R, T, gamma
        self.rt = R * T
        self.cr = (2.0 / (gamma + 1.0)) ** (gamma / (gamma - 1.0))          # eq. 2.14
        self.k_sub = math.sqrt(2.0 * gamma / ((gamma - 1.0) * self.rt))      # eq. 2.10
        self.k_son = math.sqrt(gamma / self.rt * self.cr ** ((gamma + 1.0) / gamma))   # eq. 2.11
        self.a, self.b = 2.0 / gamma, (gamma + 1.0) / gamma
        self.eps = 1e-4                     # linear band near PR = 1 (thesis-notes)
        pr = 1.0 - self.eps
        self.f_eps = math.sqrt(pr ** self.a - pr ** self.b)

    def psi(self, pr):
        """Flow function of the pressure ratio down/up, in [0, 1]."""
        if pr <= self.cr:
            return self.k_son
        if pr >= 1.0:
            return 0.0
        if 1.0 - pr < self.eps:
            return self.k_sub * self.f_eps * (1.0 - pr) / self.eps
        return self.k_sub * math.sqrt(pr ** self.a - pr ** self.b)

    def orifice(self, cda, p1, p2):
        """Mass flow from p1 to p2 (negative if p2 > p1), absolute pressures."""
        if cda <= 0.0:
            return 0.0
        if p1 >= p2:
            if p1 <= 0.0:
                return 0.0
            return cda * p1 * self.psi(p2 / p1)
        if p2 <= 0.0:
            return 0.0
        return -cda * p2 * self.psi(p1 / p2)

    def pipe(self, L, D, f, p1, p2):
        """Isothermal compressible pipe flow p1 -> p2 (Darcy-Weisbach, the
        kinetic term neglected), never choking:
            P1^2 - P2^2 = f (L / D) R T (w / A)^2.
        f = max(64 / Re, f_turb): laminar below, f_turb above; f_turb is the
        given constant, or with f = None Blasius' 0.316 Re^-0.25 (smooth
        tube), Re = (w / A) D / mu."""
        d2 = p1 * p1 - p2 * p2
        if d2 == 0.0:
            return 0.0
        ap = math.pi * D * D / 4.0
        mag = abs(d2)
        if f is None:
            w_turb = ap * (mag * D * (D / MU_AIR) ** 0.25 / (0.316 * L * self.rt)) ** (1.0 / 1.75)
        else:
            w_turb = ap * math.sqrt(D * mag / (f * L * self.rt))
        w_lam = ap * D * D * mag / (64.0 * MU_AIR * L * self.rt)
        w = min(w_turb, w_lam)
        return w if d2 > 0 else -w


def boyle_pst(veh, fx=None):
    """Steady system pressure of eq. 2.26 (state units of the thesis = the
    supply reading), with effect volumes (worn linings, extra lines)."""
    fr, re_ = veh["front"], veh["rear"]
    vmax_f, vmax_r = fr["vmax"], re_["vmax"]
    extra = 0.0
    if fx is not None:
        vmax_f += fr["area"] * fx.extra_stroke_m["front"]
        vmax_r += re_["area"] * fx.extra_stroke_m["rear"]
        extra = fx.extra_volume_m3["front"] + fx.extra_volume_m3["rear"]
    v_pipes = sum(tube_volume(d, L) for d, L in veh["pipes"])
    vs = veh["v_tank_f"] + veh["v_tank_r"]
    vtot = vs + fr["count"] * vmax_f + re_["count"] * vmax_r + v_pipes + extra
    return veh["p_supply"] * vs / vtot


# --------------------------------------------------------------------------
# the hybrid ODE

SEATED, FREE, STOP = 0, 1, 2
X_EPS = 1e-12             # m, see ThesisModel.events
F_EPS = 1e-9              # N


class Piston:
    """Chamber push rod (eqs. 2.3-2.6) or relay piston (eqs. 2.8-2.9)."""

    def __init__(self, m, b, k, fpl, fload, area, xmax, p_back):
        self.m, self.b, self.k, self.fpl, self.fload = m, b, k, fpl, fload
        self.area, self.xmax, self.p_back = area, xmax, p_back

    def force(self, p, x, v):
        """Net force on the free body (without contact forces)."""
        return (p - self.p_back) * self.area - self.k * x - self.fpl - self.b * v - self.fload


class ThesisModel:
    """The thesis convention.  State: [P_f, x_f, v_f, P_rv, x_rv, v_rv, P_r, x_r, v_r,
    (P_port_f), (P_port_r)] in the thesis's state units (0-based, Pa)."""

    mode = "thesis"

    def __init__(self, veh, fx=None):
        fx = fx or Effects()
        self.veh, self.fx = veh, fx
        self.gas = Gas(veh["R"], veh["T"])
        patm = veh["p_atm"]
        self.patm = patm
        self.pst = boyle_pst(veh, fx)
        fb, rl = veh["fbv"], veh["relay"]
        self.cda_fbv = fb["cd"] * fb["area"]
        self.cda_relay = rl["cd"] * rl["orifice"]
        self.p_pred = fb["pred"]
        self.p_th = rl["threshold"] if fx.relay_opening_pa is None else fx.relay_opening_pa
        self.t_open = {c: fb["t_act"] + fx.dead_time_s[c] for c in CIRCUITS}
        ch = {}
        for c in CIRCUITS:
            p = veh[c]
            ch[c] = dict(n=p["count"], area=p["area"], v0=p["v0"] + fx.extra_volume_m3[c] / p["count"],
                         pist=Piston(p["m"], p["b"], p["k"], p["fpl"], p["fload"], p["area"],
                                     p["xmax"] + fx.extra_stroke_m[c], patm),
                         leak=fx.leak_cda_m2[c], n_poly=fx.polytropic_n[c], pipe=fx.pipe[c])
            if fx.pipe[c] is not None:
                L, D, f = fx.pipe[c]
                vp = tube_volume(D, L)
                ch[c]["v_port"] = vp / 2.0
                ch[c]["v0"] += vp / 2.0 / p["count"]
        self.ch = ch
        dcl, lcl = veh["control_line"]
        self.v_rv0 = rl["v0"] + tube_volume(dcl, lcl)           # eq. 2.24
        self.relay = Piston(rl["m"], rl["b"], rl["k"], rl["fpl"], 0.0, rl["area"], rl["xmax"], 0.0)
        self.n_rv = fx.polytropic_n["rear"]
        self.i_port = {}
        n = 9
        for c in CIRCUITS:
            if ch[c]["pipe"] is not None:
                self.i_port[c] = n
                n += 1
        self.ny = n

    # --- discrete mode: pistons f, rv, r; valve flags
    def initial(self):
        y = np.zeros(self.ny)
        mode = dict(pist=[SEATED, SEATED, SEATED], front_open=False, relay_open=False,
                    fbv={c: False for c in CIRCUITS})
        return y, mode

    def breakpoints(self):
        return sorted(set(self.t_open.values()))

    def inputs_constant(self, t0, t1):
        """The commands are steps at the breakpoints: constant between them."""
        return True

    def at_breakpoint(self, t, y, mode):
        for c in CIRCUITS:
            if t >= self.t_open[c] - 1e-12:
                mode["fbv"][c] = True

    def _pistons(self):
        return [(self.ch["front"]["pist"], 0, None), (self.relay, 3, None), (self.ch["rear"]["pist"], 6, None)]

    def rhs(self, t, y, mode):
        g = self.gas
        dy = [0.0] * self.ny
        pst = self.pst
        # FBV port 21 -> control line + relay control chamber (eqs. 2.12, 2.23-2.25)
        prv = y[3]
        w_r = g.orifice(self.cda_fbv, pst, prv) if mode["fbv"]["rear"] else 0.0
        # FBV port 22 -> front (open while P_rv > P_FBV), relay -> rear (eqs. 2.10-2.16)
        for c, i0, open_ in (("front", 0, mode["fbv"]["front"] and mode["front_open"]),
                             ("rear", 6, mode["relay_open"])):
            cd = self.ch[c]
            cda = self.cda_fbv if c == "front" else self.cda_relay
            p = y[i0]
            if cd["pipe"] is None:
                w_in = g.orifice(cda, pst, p) / cd["n"] if open_ else 0.0
            else:
                ip = self.i_port[c]
                pp = y[ip]
                w_v = g.orifice(cda, pst, pp) if open_ else 0.0
                L, D, f = cd["pipe"]
                w_p = g.pipe(L, D, f, pp, p)
                dy[ip] = g.rt / cd["v_port"] * (w_v - w_p) * cd["n_poly"]
                w_in = w_p / cd["n"]
            if cd["leak"] > 0.0 and p > self.patm:
                # outflow only: below P_atm the 0-based state is the convention's
                # "at rest", and an inflow into its vacuum would be an artefact
                w_in -= g.orifice(cd["leak"], p, self.patm)
            self._chamber(y, dy, i0, cd, w_in, mode["pist"][0 if c == "front" else 2])
        # relay control node
        pist = self.relay
        x, v = y[4], y[5]
        vol = self.v_rv0 + pist.area * x
        acc = self._mech(pist, prv, x, v, mode["pist"][1])
        dy[4], dy[5] = (v, acc) if mode["pist"][1] == FREE else (0.0, 0.0)
        vdot = pist.area * dy[4]
        dy[3] = self.n_rv * g.rt / vol * (w_r - prv * vdot / g.rt)
        return dy

    def _mech(self, pist, p, x, v, pm):
        if pm != FREE:
            return 0.0
        return pist.force(p, x, v) / pist.m

    def _chamber(self, y, dy, i0, cd, w, pm):
        g = self.gas
        p, x, v = y[i0], y[i0 + 1], y[i0 + 2]
        pist = cd["pist"]
        if pm == FREE:
            dy[i0 + 1] = v
            dy[i0 + 2] = pist.force(p, x, v) / pist.m
        vol = cd["v0"] + cd["area"] * x                    # eqs. 2.19/2.20
        vdot = cd["area"] * dy[i0 + 1]                     # eqs. 2.21/2.22
        dy[i0] = cd["n_poly"] * g.rt / vol * (w - p * vdot / g.rt)   # eqs. 2.17/2.18

    # --- events: list of (function(y) -> value, direction, handler)
    def events(self, mode):
        ev = self.piston_events(mode)
        ev.append((lambda y: y[3] - self.p_pred, -1 if mode["front_open"] else 1, ("front_open", None, None)))
        ev.append((lambda y: y[3] - self.p_th, -1 if mode["relay_open"] else 1, ("relay_open", None, None)))
        return ev

    def piston_events(self, mode):
        ev = []
        for k, (pist, i0, _) in enumerate(self._pistons()):
            pm = mode["pist"][k]
            # The contact events sit a hair (X_EPS, F_EPS) beyond the contact, so
            # that an event is never found at the start of the segment that the
            # previous one began (solve_ivp takes a zero there for a root).
            if pm == SEATED:
                # leaves the seat when the pressure force exceeds F_PL + F_load
                ev.append((lambda y, pist=pist, i0=i0: pist.force(y[i0], 0.0, 0.0) - F_EPS, 1, ("pist", k, FREE)))
            elif pm == FREE:
                ev.append((lambda y, i0=i0: y[i0 + 1] + X_EPS, -1, ("pist", k, SEATED)))
                ev.append((lambda y, i0=i0, pist=pist: y[i0 + 1] - pist.xmax - X_EPS, 1, ("pist", k, STOP)))
            else:
                ev.append((lambda y, pist=pist, i0=i0: pist.force(y[i0], pist.xmax, 0.0) + F_EPS, -1,
                           ("pist", k, FREE)))
        return ev

    def apply(self, tag, y, mode):
        kind, k, new = tag
        if kind == "pist":
            pist, i0, _ = self._pistons()[k]
            if new == SEATED:
                y[i0 + 1] = 0.0
                y[i0 + 2] = 0.0
                # inelastic seat: stays seated unless the force already lifts it
                new = FREE if pist.force(y[i0], 0.0, 0.0) > 0.0 else SEATED
            elif new == STOP:
                y[i0 + 1] = pist.xmax
                y[i0 + 2] = 0.0
                new = FREE if pist.force(y[i0], pist.xmax, 0.0) < 0.0 else STOP
            elif mode["pist"][k] == SEATED:
                y[i0 + 1] = 0.0
                y[i0 + 2] = 0.0
            else:
                y[i0 + 1] = pist.xmax
                y[i0 + 2] = 0.0
            mode["pist"][k] = new
        else:
            mode[kind] = not mode[kind]

    # --- outputs (gauge readings of the convention; the states read as gauge)
    def outputs(self, y):
        """y: (ny, N) -> dict of channel arrays, Pa gauge."""
        n = y.shape[1]
        pf, prv, pr = y[0], y[3], y[6]
        p22 = y[self.i_port["front"]] if "front" in self.i_port else pf
        pst = np.full(n, self.pst)
        return dict(P_f=pf, P_r=pr, P_21=prv, P_22=p22, P_tank_f=pst, P_tank_r=pst.copy(),
                    x_f=y[1], x_r=y[7], x_rv=y[4])

    def pedal(self, t):
        """Pedal travel 0..1: the pedal moves from t = 0 and is fully down at
        actuation_time, where the FBV opens (thesis: actuation time 0.04 s)."""
        ta = self.veh["fbv"]["t_act"]
        return np.clip(t / ta, 0.0, 1.0) if ta > 0 else (t >= 0).astype(float)


# --------------------------------------------------------------------------
# the hybrid integrator

class Trajectory:
    def __init__(self, model, segs, nevents):
        self.model, self.segs, self.nevents = model, segs, nevents
        self.t_end = segs[-1][1]

    def states(self, t):
        t = np.asarray(t, dtype=float)
        y = np.zeros((self.model.ny, t.size))
        for t0, t1, sol, yconst in self.segs:
            sel = (t >= t0) & (t <= t1)
            if not sel.any():
                continue
            if sol is None:
                y[:, sel] = yconst[:, None]
            else:
                y[:, sel] = sol(t[sel])
        y[:, t < 0] = self.segs[0][3][:, None]
        return y

    def outputs(self, t):
        return self.model.outputs(self.states(t))


def simulate(model, t_end=2.0, rtol=1e-8, max_step=2e-3, max_events=500, method="LSODA"):
    """Integrates the hybrid system to t_end.  Returns a Trajectory."""
    y, mode = model.initial()
    t = 0.0
    bps = [b for b in model.breakpoints() if b > 0.0] + [t_end]
    segs = []
    nev = 0
    atol = np.array([1e-3 if i in (0, 3, 6) or i >= 9 else (1e-10 if i in (1, 4, 7) else 1e-8)
                     for i in range(model.ny)])
    model.at_breakpoint(0.0, y, mode)
    while t < t_end - 1e-12:
        t_next = min(b for b in bps if b > t + 1e-12)
        evs = model.events(mode)
        funcs = []
        for fn, direction, _tag in evs:
            def g(tt, yy, fn=fn):
                return fn(yy)
            g.terminal = True
            g.direction = direction
            funcs.append(g)
        # a quiescent state (nothing moves, no flow) needs no integration
        d0 = np.asarray(model.rhs(t, y, mode))
        if not np.any(d0) and model.inputs_constant(t, t_next):
            segs.append((t, t_next, None, y.copy()))
            t = t_next
            model.at_breakpoint(t, y, mode)
            continue
        sol = solve_ivp(lambda tt, yy: model.rhs(tt, yy, mode), (t, t_next), y, method=method,
                        rtol=rtol, atol=atol, max_step=max_step, events=funcs, dense_output=True)
        if sol.status < 0:
            raise RuntimeError(f"integration failed at t={t}: {sol.message}")
        if sol.status == 1:
            # the earliest terminal event
            k_best, t_best = None, None
            for k, te in enumerate(sol.t_events):
                if te.size and (t_best is None or te[0] < t_best):
                    k_best, t_best = k, te[0]
            y_new = sol.y_events[k_best][0].copy()
            segs.append((t, t_best, sol.sol, y.copy()))
            t = t_best
            y = y_new
            model.apply(evs[k_best][2], y, mode)
            nev += 1
            if nev > max_events:
                raise RuntimeError(f"more than {max_events} events by t={t}")
        else:
            segs.append((t, t_next, sol.sol, y.copy()))
            t = t_next
            y = sol.y[:, -1].copy()
            model.at_breakpoint(t, y, mode)
    return Trajectory(model, segs, nev)


def crossing_time(t, v, level):
    """First time v reaches level (linear interpolation), or nan."""
    idx = np.nonzero(v >= level)[0]
    if idx.size == 0:
        return float("nan")
    i = idx[0]
    if i == 0:
        return float(t[0])
    return float(t[i - 1] + (level - v[i - 1]) * (t[i] - t[i - 1]) / (v[i] - v[i - 1]))


# --------------------------------------------------------------------------
# self-check against the thesis

THESIS_TIMES = {      # thesis-notes.md "Numbers to reproduce" (Tables 5.2, 5.4, 5.6)
    "serial": (0.59, 0.49), "prototype": (0.74, 0.50),
    "DP1": (0.70, 0.46), "DP2": (0.68, 0.50), "DP3": (0.65, 0.46),
    "DP4": (0.60, 0.50), "DP5": (0.57, 0.46),
}


def response_times(veh, fx=None, dt=1e-5):
    m = ThesisModel(veh, fx)
    tr = simulate(m)
    t = np.arange(0.0, 2.0, dt)
    o = tr.outputs(t)
    thr = 0.75 * veh["p_supply"]            # 75 % of cut-in in model units (thesis-notes)
    return crossing_time(t, o["P_f"], thr), crossing_time(t, o["P_r"], thr), m, tr, t, o


def selfcheck():
    t0 = __import__("time").time()
    rows = []
    worst = 0.0
    sq = []
    for name, (tf, trr) in THESIS_TIMES.items():
        veh = load_vehicle(name)
        rf, rr, m, tr, t, o = response_times(veh)
        for lab, mine, th in (("front", rf, tf), ("rear", rr, trr)):
            rows.append((name, "response time " + lab, th, mine))
            worst = max(worst, abs(mine - th))
            sq.append((mine - th) ** 2)
        if name == "serial":
            serial = (m, tr, t, o, veh)
    print(f"{'vehicle':10s} {'quantity':40s} {'thesis':>10s} {'indep':>10s} {'diff':>10s}")
    for name, q, th, mine in rows:
        print(f"{name:10s} {q:40s} {th:10.2f} {mine:10.4f} {mine - th:+10.4f}")
    print(f"14 response times: rms {1e3 * math.sqrt(sum(sq) / len(sq)):.1f} ms, worst {1e3 * worst:.1f} ms "
          f"(thesis prints 0.01 s)")
    m, tr, t, o, veh = serial
    g = m.gas
    print(f"serial P_st (eq. 2.26) = {m.pst:.1f} Pa (thesis-notes: 6.681e5)")
    wf = g.orifice(m.cda_fbv, m.pst, 0.0) / veh["front"]["count"]
    wrv = g.orifice(m.cda_relay, m.pst, 0.0) / veh["rear"]["count"]
    wr = g.orifice(m.cda_fbv, m.pst, 0.0)
    for lab, mine, th in (("w_f (per front chamber)", wf, 0.004106), ("w_rv (per rear chamber)", wrv, 0.007665),
                          ("w_r (FBV port 21)", wr, 0.01643)):
        print(f"serial     choked flow {lab:28s} {th:10.6f} {mine:10.6f} {100 * (mine / th - 1):+9.2f}%")
    xmax = veh["front"]["xmax"]
    for lab, key, th in (("front", "x_f", 0.18), ("rear", "x_r", 0.27)):
        ts = crossing_time(t, o[key], xmax * (1 - 1e-9))
        print(f"serial     push rod at hard stop {lab:18s} {th:10.2f} {ts:10.4f} {ts - th:+10.4f}")
    lvl = g.cr * m.pst
    for lab, key, th in (("front", "P_f", 0.37), ("rear", "P_r", 0.37), ("relay control", "P_21", 0.11)):
        ts = crossing_time(t, o[key], lvl)
        print(f"serial     flow unchokes {lab:26s} {th:10.2f} {ts:10.4f} {ts - th:+10.4f}")
    for lab, key, th in (("front", "P_f", 0.84), ("rear", "P_r", 0.62), ("relay control", "P_21", 0.21)):
        ts = crossing_time(t, o[key], 0.999 * m.pst)
        print(f"serial     reaches P_st (99.9 %) {lab:18s} {th:10.2f} {ts:10.4f} {ts - th:+10.4f}")
    print(f"serial: {tr.nevents} events located; self-check took {__import__('time').time() - t0:.2f} s")
    return worst


def read_sim_csv(path):
    with open(path, encoding="utf-8") as fh:
        lines = [ln for ln in fh if not ln.startswith("#")]
    head = lines[0].strip().split(",")
    data = np.array([[float(x) for x in ln.strip().split(",")] for ln in lines[1:]])
    return {h: data[:, i] for i, h in enumerate(head)}


def compare_binary(vehicle="serial", dt="0.001", effect_args=(), fx=None, binary=None, quiet=False):
    """Runs `airbrake sim --mode thesis` and returns the max |difference| per
    channel, in bar, at the binary's sample times."""
    import subprocess
    import tempfile
    binary = binary or os.path.join(ROOT, "build", "airbrake")
    with tempfile.TemporaryDirectory() as td:
        out = os.path.join(td, "x.csv")
        cmd = [binary, "sim", "--mode", "thesis", "--vehicle", vehicle, "--dt", dt, "--out", out]
        for e in effect_args:
            cmd += ["--effect", e]
        subprocess.run(cmd, check=True, capture_output=True)
        ref = read_sim_csv(out)
    veh = load_vehicle(vehicle)
    m = ThesisModel(veh, fx)
    tr = simulate(m)
    o = tr.outputs(ref["t_s"])
    res = {}
    for ch in ("P_f", "P_r", "P_21", "P_22", "P_tank_f", "P_tank_r"):
        d = o[ch] / 1e5 - ref[ch + "_bar"]
        i = int(np.argmax(np.abs(d)))
        res[ch] = (float(abs(d[i])), float(ref["t_s"][i]), float(np.sqrt(np.mean(d * d))))
    if not quiet:
        print(f"{vehicle} thesis mode, binary --dt {dt} {' '.join(effect_args)}")
        for ch, (mx, tm, rms) in res.items():
            print(f"  {ch:9s} max |diff| {1e3 * mx:8.2f} mbar at t = {tm:.4f} s, rms {1e3 * rms:7.3f} mbar")
    return res


if __name__ == "__main__":
    if "--selfcheck" in sys.argv:
        w = selfcheck()
        sys.exit(0 if w < 0.010 else 1)
    if "--compare-binary" in sys.argv:
        # [--binary PATH] [--max-mbar X]: exit 1 if any channel differs by more
        binp = sys.argv[sys.argv.index("--binary") + 1] if "--binary" in sys.argv else None
        lim = float(sys.argv[sys.argv.index("--max-mbar") + 1]) if "--max-mbar" in sys.argv else None
        worst = 0.0
        for veh in ("serial", "prototype"):
            for dt in ("0.001", "0.0001"):
                r = compare_binary(veh, dt, binary=binp)
                worst = max(worst, max(v[0] for v in r.values()))
        print(f"largest difference {1e3 * worst:.2f} mbar" + (f" (limit {lim} mbar)" if lim else ""))
        sys.exit(1 if lim is not None and 1e3 * worst > lim else 0)
    print(__doc__)
