"""physical.py -- the physically consistent mode of the independent
implementation (brake.py), from README "The physical mode" and the comments
of model/model.h; not from the C code.

  - absolute pressures inside, gauge at the outputs; atmosphere P_atm behind
    every piston (chamber force (P - P_atm) A_b, relay (P_c - P_atm) A_rv)
    and at every exhaust; orifice flow (eqs. 2.10-2.16) either way;
  - FBV: a dual-circuit graduating valve.  The pedal travel sets the port-21
    target by the characteristic curve (vehicle [fbv_curve], else the
    default `airbrake params` prints); port 22's target is that minus the
    predominance P_FBV, not clamped at P_atm (at rest it lies below the
    atmosphere: the exhaust stays fully open down to it) (this file's
    reading: both targets follow the pedal, so a dead time of one circuit's
    command delays that circuit only).
    Inlet seat (from the tank) and exhaust seat (to atmosphere) each open in
    proportion to the pressure error, fully at fbv.band;
  - relay valve: balanced, delivery target = control - relay.crack; inlet
    (rear tank -> rear chambers) only while its piston is off the seat,
    exhaust to atmosphere, both in proportion to the error, fully at
    relay.band; the thesis's piston mechanics;
  - chambers start at atmosphere and retract under their return springs;
  - tanks start at the cut-in pressure and drain by their mass balance
    (isothermal); no compressor;
  - lines="delivery" (default; README "Delivery lines", issue 10): the
    valves' physical-mode seats fbv.inlet_area / relay.inlet_area, the
    delivery chambers fbv.port_volume / relay.port_volume, and the lines
    [front_line] (port 22 -> front chambers), [control_line] (port 21 ->
    relay control chamber, which the relay balances against) and
    [rear_line] (relay delivery -> rear chambers) of the vehicle file
    (`base =` followed) as ladders of pressure nodes (class Ladder: its own
    friction blend and root finder); P_21 / P_22 at the valve.  Segments:
    segments="model" (default) the counts README says the model takes with
    the calibrated files (MODEL_SEGMENTS; 0 = the line lumped with its
    chambers), "file" the files' `segments` (3 / 3 / 2), or a dict.  The
    model's counts are not converged: against 8 nodes per line they are
    up to 0.15 bar (serial P_f) / 0.26 bar (prototype P_r) off, R13 times
    serial 4.5 / 6.2 ms, prototype 1.9 / 19.7 ms (11.5 of it the dropped
    delivery chamber, below).
    lumped_port="keep" (default: a lumped line's far node still holds the
    valve's delivery chamber, as `airbrake sim` does) or "drop" (the binary
    before the fix).
  - lines="lumped" (README at a4cecc1; data of a different structure): the [pipes] volume less
    the control line fills with the chambers, pipes.front_share of it on
    the front axle; lines="none" leaves it out; lines="pipes" (the
    structure issue 10 asks for): delivery lines as pipes, one lumped
    segment each (half its volume at the valve, half at the far end),
    isothermal Darcy flow with laminar/Blasius friction (Gas.pipe, f=None):
    FBV port 22 -> front chambers, relay delivery -> rear chambers, FBV
    port 21 -> relay control (the control line); P_21 and P_22 are then
    read at the valve.  Geometry: `line_geometry` {front|rear|control:
    (length m, inner diameter m)}; default: the control line of the
    vehicle, and the [pipes] volume less the control line split by
    front_share into 8 mm lines of equal volume (an assumption, stated).
The hidden effects of brake.Effects act as in the thesis mode; the relay
opening pressure (relay_opening_pa) is here the crack pressure, gauge.
"""
import math

import numpy as np

import brake
from brake import CIRCUITS, FREE, MU_AIR, SEATED, Effects, Piston, tube_volume

# `airbrake params` [fbv_curve] default (README: "a typical default")
DEFAULT_TRAVEL = ([0.0, 0.05, 0.20, 0.50, 0.80, 0.90, 1.00], [0.0, 0.0, 0.8e5, 3.5e5, 7e5, 8.5e5, 12e5])


class Pedal:
    """Pedal travel 0..1: ramp to `level` over `rise` s from `at`, hold, then
    release over `release` s (release None: held)."""

    def __init__(self, at=0.0, rise=0.2, level=1.0, hold=None, release=None):
        self.at, self.rise, self.level, self.hold, self.release = at, rise, level, hold, release

    def knots(self):
        k = [self.at, self.at + self.rise]
        if self.hold is not None:
            k.append(self.at + self.rise + self.hold)
            k.append(self.at + self.rise + self.hold + (self.release or 0.0))
        return k

    def scalar(self, t):
        """The same for one float (the right-hand side calls it)."""
        if self.rise > 0:
            up = min(max((t - self.at) / self.rise, 0.0), 1.0)
        else:
            up = 1.0 if t >= self.at else 0.0
        v = self.level * up
        if self.hold is not None:
            t_rel = self.at + self.rise + self.hold
            if self.release:
                v *= 1.0 - min(max((t - t_rel) / self.release, 0.0), 1.0)
            elif t >= t_rel:
                v = 0.0
        return v

    def __call__(self, t):
        t = np.asarray(t, dtype=float)
        up = np.clip((t - self.at) / self.rise, 0.0, 1.0) if self.rise > 0 else (t >= self.at).astype(float)
        v = self.level * up
        if self.hold is not None:
            t_rel = self.at + self.rise + self.hold
            if self.release:
                v = v * (1.0 - np.clip((t - t_rel) / self.release, 0.0, 1.0))
            else:
                v = np.where(t >= t_rel, 0.0, v)
        return v


# ---------------------------------------------------------------------------
# delivery lines (README "Delivery lines", model.h top comment)

RE_CROSS = (64.0 / 0.3164) ** (1.0 / 0.75)   # laminar 64/Re = Blasius 0.3164 Re^-1/4 here (~1191)

# The segment counts README "Delivery lines" says the model takes with the
# calibrated files (its stability rule, which this file does not share):
# serial 1 / 2 / 1, prototype 2 / 2 / lumped (front / control / rear), 0 =
# lumped.  The DP files change neither the lines nor the valves of their base.
MODEL_SEGMENTS = {"serial": {"front": 1, "control": 2, "rear": 1},
                  "prototype": {"front": 2, "control": 2, "rear": 0}}


def segment_counts(veh, segments="model"):
    """{front|rear|control: nodes}: "file" = the vehicle file's `segments`
    (at most), "model" = MODEL_SEGMENTS for the vehicles README names (by the
    base-most file), else the file's; or a dict."""
    if isinstance(segments, dict):
        return dict(segments)
    own = {k: veh["lines"][k]["segments"] for k in ("front", "rear", "control")}
    if segments == "file":
        return own
    if segments != "model":
        raise ValueError(f"segments: '{segments}' (valid: model, file, or a dict)")
    return dict(MODEL_SEGMENTS.get(veh["root"], own))


class Ladder:
    """A delivery line: `count` pipes of length L, inner diameter d, minor
    losses K (whole line), cut into n pieces; pressure node i sits at i L / n
    (node 0 at the valve: half a piece plus the valve's delivery chamber;
    inner nodes a whole piece); the last half piece is the far node's (the
    chambers').  Piece i joins node i to node i + 1 (the last: to the far
    node) by isothermal compressible Darcy-Weisbach flow, the kinetic term
    left out:
        P1^2 - P2^2 = R T (w / A)^2 (f l / d + K / n),  A = count pi d^2 / 4,
    f(Re) = max(64 / Re, 0.3164 Re^-1/4) (this file's blend: continuous, the
    two meet at Re ~1191), Re = (w / A) d / mu.  n = 0: no ladder, the whole
    line and the delivery chamber go to the far node (v_far)."""

    def __init__(self, gas, ln, n, v_port, lumped_port="keep"):
        self.gas, self.n = gas, int(n)
        d, L, cnt = ln["d"], ln["L"], ln["count"]
        self.A = cnt * math.pi * d * d / 4.0
        v_line = self.A * L
        if self.n <= 0:
            # "keep": the valve's delivery chamber is air the valve must still fill
            # (this file's reading); "drop": without it, as `airbrake sim` behaves
            # (measured: prototype rear, README "Delivery lines" does not say)
            self.v_far, self.v = v_line + (v_port if lumped_port == "keep" else 0.0), []
            return
        lp = L / self.n
        self.v = [v_port + self.A * lp / 2.0] + [self.A * lp] * (self.n - 1)
        self.v_far = self.A * lp / 2.0
        self.b = lp / d                            # l / d of a piece
        self.k = ln["k"] / self.n
        # (P1^2 - P2^2) q_scale = Re^2 (f l/d + K)
        self.q_scale = d * d / (gas.rt * MU_AIR * MU_AIR)
        self.w_per_re = MU_AIR * self.A / d
        self.q_cross = RE_CROSS * RE_CROSS * (64.0 / RE_CROSS * self.b + self.k)
        self.y0 = None

    def re_of(self, q):
        """Re from q = Re^2 (f(Re) l/d + K) >= 0 (g(Re) increasing)."""
        a, k = 64.0 * self.b, self.k
        if q <= self.q_cross:                     # laminar: k Re^2 + a Re = q
            if k <= 0.0:
                return q / a
            return 2.0 * q / (a + math.sqrt(a * a + 4.0 * k * q))
        c = 0.3164 * self.b                       # c Re^1.75 + k Re^2 = q
        re = (q / c) ** (1.0 / 1.75)
        if k > 0.0:
            re = min(re, math.sqrt(q / k))        # an upper bound: Newton descends to the root
        for _ in range(30):
            h = c * re ** 1.75 + k * re * re - q
            dh = 1.75 * c * re ** 0.75 + 2.0 * k * re
            step = h / dh
            re -= step
            if abs(step) < 1e-12 * re:
                break
        return re

    def flow(self, p1, p2):
        d2 = p1 * p1 - p2 * p2
        if d2 == 0.0:
            return 0.0
        w = self.w_per_re * self.re_of(abs(d2) * self.q_scale)
        return w if d2 > 0.0 else -w

    def rhs(self, y, dy, w_in, p_far):
        """Node derivatives (isothermal) for w_in into node 0; returns the
        flow into the far node (all pipes)."""
        rt, i0, n = self.gas.rt, self.y0, self.n
        w_prev = w_in
        for i in range(n):
            p_next = y[i0 + i + 1] if i + 1 < n else p_far
            w = self.flow(y[i0 + i], p_next)
            dy[i0 + i] = rt / self.v[i] * (w_prev - w)
            w_prev = w
        return w_prev


class PhysicalModel(brake.ThesisModel):
    """State: [P_f, x_f, v_f, P_c, x_rv, v_rv, P_r, x_r, v_r, P_tank_f, P_tank_r,
    (P_port_f), (P_port_r)], absolute Pa."""

    mode = "physical"

    def __init__(self, veh, fx=None, pedal=None, lines="delivery", curve=None, line_geometry=None,
                 segments="model", lumped_port="keep"):
        fx = fx or Effects()
        super().__init__(veh, fx)
        self.pedal_fn = pedal or Pedal()
        patm = self.patm
        self.curve = curve or DEFAULT_TRAVEL
        fb, rl = veh["fbv"], veh["relay"]
        self.cda_fbv_exh = fb["cd"] * fb["exh_area"]
        self.cda_relay_exh = rl["cd"] * rl["exh_area"]
        self.band_fbv, self.band_relay = fb["band"], rl["band"]
        self.crack = rl["crack"] if fx.relay_opening_pa is None else fx.relay_opening_pa
        self.relay = Piston(rl["m"], rl["b"], rl["k"], rl["fpl"], 0.0, rl["area"], rl["xmax"], patm)
        for c in CIRCUITS:
            self.ch[c]["pist"].p_back = patm
        if lines is True:
            lines = "lumped"
        if lines not in ("delivery", "lumped", "none", "pipes"):
            raise ValueError(f"lines: '{lines}' (valid: delivery, lumped, none, pipes)")
        self.lines = lines
        self.ladder = {}                           # line -> Ladder (lines="delivery")
        dcl, lcl = veh["control_line"]
        v_p = sum(tube_volume(d, L) for d, L in veh["pipes"]) - tube_volume(dcl, lcl)
        share = {"front": veh["front_share"], "rear": 1.0 - veh["front_share"]}
        self.control_pipe = None
        if lines == "lumped":
            for c in CIRCUITS:
                self.ch[c]["v0"] += share[c] * v_p / veh[c]["count"]
        elif lines == "pipes":
            d8 = 0.008
            geo = {c: (share[c] * v_p / tube_volume(d8, 1.0), d8) for c in CIRCUITS}
            geo["control"] = (lcl, dcl)
            geo.update(line_geometry or {})
            self.line_geometry = geo
            for c in CIRCUITS:
                if fx.pipe[c] is not None:
                    raise ValueError("lines='pipes' and a pipe_darcy effect on the same circuit")
                L, D = geo[c]
                self.ch[c]["pipe"] = (L, D, None)
                vp = tube_volume(D, L)
                self.ch[c]["v_port"] = vp / 2.0
                self.ch[c]["v0"] += vp / 2.0 / veh[c]["count"]
            L, D = geo["control"]
            self.control_pipe = (L, D, None)
            vc = tube_volume(D, L)
            self.v_rv0 = rl["v0"] + vc / 2.0        # the relay end of the control line
            self.v_port21 = vc / 2.0                # the valve end
        if lines == "delivery":
            self._delivery(veh, fx, segments, lumped_port)
        self.v_tank = {"front": veh["v_tank_f"], "rear": veh["v_tank_r"]}
        self.p_tank0 = veh["p_supply"] + patm
        # states 9, 10: tanks; ports after them
        self.i_port = {}
        n = 11
        for c in CIRCUITS:
            if self.ch[c]["pipe"] is not None:
                self.i_port[c] = n
                n += 1
        self.i_21 = None
        if self.control_pipe is not None:
            self.i_21 = n
            n += 1
        for name, lad in self.ladder.items():
            lad.y0 = n
            n += lad.n
        self.ny = n

    def _delivery(self, veh, fx, segments, lumped_port):
        """The structure of README "Delivery lines" (issue 10): the valves' own
        seat areas (fbv.inlet_area, relay.inlet_area), and each line a ladder
        (class Ladder) from the valve to its chambers / the relay control
        chamber."""
        fb, rl = veh["fbv"], veh["relay"]
        if fb["inlet_area"] <= 0.0 or rl["inlet_area"] <= 0.0:
            raise ValueError(f"{veh['name']}: lines='delivery' needs fbv.inlet_area and relay.inlet_area")
        self.cda_fbv = fb["cd"] * fb["inlet_area"]
        self.cda_relay = rl["cd"] * rl["inlet_area"]
        n_seg = segment_counts(veh, segments)
        self.segments = n_seg
        port_v = {"front": fb["port_volume"], "control": fb["port_volume"], "rear": rl["port_volume"]}
        self.v_rv0 = rl["v0"]                      # V_0_rv, control line excluded (model.h)
        for name in ("front", "rear", "control"):
            ln = veh["lines"][name]
            if ln is None:
                raise ValueError(f"{veh['name']}: lines='delivery' needs [{name}_line]")
            if name != "control" and fx.pipe[name] is not None:
                raise ValueError("lines='delivery' and a pipe_darcy effect on the same circuit")
            lad = Ladder(self.gas, ln, n_seg[name], port_v[name], lumped_port)
            # the far end: the last half piece (or, lumped, the whole line and the
            # valve's delivery chamber) belongs to the chambers' node
            if name == "control":
                self.v_rv0 += lad.v_far
            else:
                self.ch[name]["v0"] += lad.v_far / veh[name]["count"]
            if lad.n > 0:
                self.ladder[name] = lad

    def initial(self):
        y = np.zeros(self.ny)
        for i in (0, 3, 6):
            y[i] = self.patm
        y[9] = y[10] = self.p_tank0
        for c, i in self.i_port.items():
            y[i] = self.patm
        for lad in self.ladder.values():
            y[lad.y0:lad.y0 + lad.n] = self.patm
        if self.i_21 is not None:
            y[self.i_21] = self.patm
        mode = dict(pist=[SEATED, SEATED, SEATED])
        return y, mode

    def breakpoints(self):
        ks = set()
        for c in CIRCUITS:
            for k in self.pedal_fn.knots():
                ks.add(k + self.fx.dead_time_s[c])
        return sorted(ks)

    def at_breakpoint(self, t, y, mode):
        pass

    def inputs_constant(self, t0, t1):
        """The pedal is linear between its knots (the breakpoints)."""
        return all(float(self.pedal_fn(t0 - d)) == float(self.pedal_fn(t1 - d))
                   for d in self.fx.dead_time_s.values())

    def events(self, mode):
        return self.piston_events(mode)

    def target21(self, t, c):
        """Port-21 target pressure, absolute, from the pedal the circuit's valve sees."""
        u = self.pedal_fn.scalar(t - self.fx.dead_time_s[c])
        xs, ys = self.curve
        if u <= xs[0]:
            return ys[0] + self.patm
        for i in range(1, len(xs)):
            if u <= xs[i]:
                return ys[i - 1] + (ys[i] - ys[i - 1]) * (u - xs[i - 1]) / (xs[i] - xs[i - 1]) + self.patm
        return ys[-1] + self.patm

    @staticmethod
    def _open(e, band):
        return min(max(e / band, 0.0), 1.0)

    def rhs(self, t, y, mode):
        g = self.gas
        dy = [0.0] * self.ny
        patm = self.patm
        ptf, ptr = y[9], y[10]
        pc = y[3]
        # FBV upper circuit: rear tank -> port 21 -> control line and relay control
        lad = self.ladder
        if "control" in lad:
            p21 = y[lad["control"].y0]
        else:
            p21 = y[self.i_21] if self.i_21 is not None else pc
        e21 = self.target21(t, "rear") - p21
        w21_in = g.orifice(self.cda_fbv * self._open(e21, self.band_fbv), ptr, p21)
        w21_ex = g.orifice(self.cda_fbv_exh * self._open(-e21, self.band_fbv), p21, patm)
        w_c = w21_in - w21_ex                      # into the control node
        if "control" in lad:
            w_c = lad["control"].rhs(y, dy, w_c, pc)
        elif self.i_21 is not None:
            L, D, f = self.control_pipe
            w_c = g.pipe(L, D, f, p21, pc)
            dy[self.i_21] = self.n_rv * g.rt / self.v_port21 * ((w21_in - w21_ex) - w_c)
        w_tank = {"front": 0.0, "rear": w21_in}
        # FBV lower circuit (front) and relay valve (rear), each into its node
        for c, i0 in (("front", 0), ("rear", 6)):
            cd = self.ch[c]
            if c in lad:
                p_port = y[lad[c].y0]
            else:
                p_port = y[self.i_port[c]] if c in self.i_port else y[i0]
            if c == "front":
                # 22 = 21 - P_FBV, not clamped at P_atm: at rest the target lies below
                # the atmosphere, so the exhaust stays fully open down to it (a clamp
                # closed it over the last fbv.band; 70 mbar off `airbrake sim` in a release)
                tgt = self.target21(t, "front") - self.p_pred
                e = tgt - p_port
                a_in, a_ex = self.cda_fbv * self._open(e, self.band_fbv), self.cda_fbv_exh * self._open(-e, self.band_fbv)
                p_sup = ptf
            else:
                e = (pc - self.crack) - p_port
                lifted = mode["pist"][1] != SEATED
                a_in = self.cda_relay * self._open(e, self.band_relay) if lifted else 0.0
                a_ex = self.cda_relay_exh * self._open(-e, self.band_relay)
                p_sup = ptr
            w_in = g.orifice(a_in, p_sup, p_port)
            w_ex = g.orifice(a_ex, p_port, patm)
            w_tank[c] += w_in
            w_valve = w_in - w_ex
            p = y[i0]
            if c in lad:
                w = lad[c].rhs(y, dy, w_valve, p) / cd["n"]
            elif cd["pipe"] is None:
                w = w_valve / cd["n"]
            else:
                ip = self.i_port[c]
                L, D, f = cd["pipe"]
                w_p = g.pipe(L, D, f, p_port, p)
                dy[ip] = cd["n_poly"] * g.rt / cd["v_port"] * (w_valve - w_p)
                w = w_p / cd["n"]
            if cd["leak"] > 0.0:
                w -= g.orifice(cd["leak"], p, patm)
            self._chamber(y, dy, i0, cd, w, mode["pist"][0 if c == "front" else 2])
        # relay control node (eqs. 2.23-2.25, atmosphere behind the piston)
        pist = self.relay
        x, v = y[4], y[5]
        if mode["pist"][1] == FREE:
            dy[4], dy[5] = v, pist.force(pc, x, v) / pist.m
        vol = self.v_rv0 + pist.area * x
        dy[3] = self.n_rv * g.rt / vol * (w_c - pc * pist.area * dy[4] / g.rt)
        # tanks drain (isothermal)
        dy[9] = -g.rt / self.v_tank["front"] * w_tank["front"]
        dy[10] = -g.rt / self.v_tank["rear"] * w_tank["rear"]
        return dy

    def outputs(self, y):
        patm = self.patm
        pf, pc, pr = y[0], y[3], y[6]
        p22 = y[self.i_port["front"]] if "front" in self.i_port else pf
        p21 = y[self.i_21] if self.i_21 is not None else pc
        if "front" in self.ladder:
            p22 = y[self.ladder["front"].y0]
        if "control" in self.ladder:
            p21 = y[self.ladder["control"].y0]
        return dict(P_f=pf - patm, P_r=pr - patm, P_21=p21 - patm, P_22=p22 - patm, P_tank_f=y[9] - patm,
                    P_tank_r=y[10] - patm, x_f=y[1], x_r=y[7], x_rv=y[4])

    def pedal(self, t):
        return self.pedal_fn(t)


def compare_binary(vehicle="serial", dt="0.0001", pedal_spec=None, pedal=None, lines="delivery", quiet=False,
                   segments="model", binary=None, lumped_port="keep", duration=None):
    """Max |difference| per channel against `airbrake sim` (physical mode), bar."""
    import os
    import subprocess
    import tempfile
    with tempfile.TemporaryDirectory() as td:
        out = os.path.join(td, "x.csv")
        cmd = [binary or os.path.join(brake.ROOT, "build", "airbrake"), "sim", "--mode", "physical", "--vehicle", vehicle,
               "--dt", dt, "--out", out]
        if pedal_spec:
            cmd += ["--pedal", pedal_spec]
        if duration:
            cmd += ["--duration", str(duration)]
        subprocess.run(cmd, check=True, capture_output=True)
        ref = brake.read_sim_csv(out)
    m = PhysicalModel(brake.load_vehicle(vehicle), pedal=pedal, lines=lines, segments=segments,
                      lumped_port=lumped_port)
    tr = brake.simulate(m, t_end=float(ref["t_s"][-1]) + 0.01)
    o = tr.outputs(ref["t_s"])
    res = {}
    for ch in ("P_f", "P_r", "P_21", "P_22", "P_tank_f", "P_tank_r"):
        d = o[ch] / 1e5 - ref[ch + "_bar"]
        i = int(np.argmax(np.abs(d)))
        res[ch] = (float(abs(d[i])), float(ref["t_s"][i]), float(np.sqrt(np.mean(d * d))))
    thr = 0.75 * brake.load_vehicle(vehicle)["p_supply"]
    rt = (brake.crossing_time(ref["t_s"], o["P_f"], thr), brake.crossing_time(ref["t_s"], o["P_r"], thr),
          brake.crossing_time(ref["t_s"], ref["P_f_bar"] * 1e5, thr), brake.crossing_time(ref["t_s"], ref["P_r_bar"] * 1e5, thr))
    if not quiet:
        print(f"{vehicle} physical mode, binary --dt {dt}; R13 times indep {rt[0]:.4f}/{rt[1]:.4f} s, "
              f"binary {rt[2]:.4f}/{rt[3]:.4f} s")
        for ch, (mx, tm, rms) in res.items():
            print(f"  {ch:9s} max |diff| {1e3 * mx:8.2f} mbar at t = {tm:.4f} s, rms {1e3 * rms:7.3f} mbar")
    return res, rt


def line_timings(vehicle, lines="pipes", line_geometry=None):
    """R13 times and the port-21/22 75 %-of-final times (issue 10's targets)."""
    veh = brake.load_vehicle(vehicle)
    m = PhysicalModel(veh, lines=lines, line_geometry=line_geometry)
    tr = brake.simulate(m, t_end=2.0)
    t = np.arange(0.0, 2.0, 1e-4)
    o = tr.outputs(t)
    thr = 0.75 * veh["p_supply"]
    res = dict(front=brake.crossing_time(t, o["P_f"], thr), rear=brake.crossing_time(t, o["P_r"], thr))
    for ch in ("P_21", "P_22"):
        res[ch + "_75"] = brake.crossing_time(t, o[ch], 0.75 * o[ch][-1])
    return res


RAMP_HOLD_RELEASE = ("ramp:time=0.2,level=60,hold=1,release=0.3", dict(rise=0.2, level=0.6, hold=1.0, release=0.3))


def check_binary(binary=None, max_mbar=None, max_r13_ms=None, lumped_port="keep", segments="model"):
    """Both vehicles, the standard application and a ramp-hold-release (4 s:
    the release to rest): prints every channel; returns False if a limit is
    exceeded."""
    ok = True
    for v in ("serial", "prototype"):
        for spec, kw, dur in ((None, None, None), (RAMP_HOLD_RELEASE[0], RAMP_HOLD_RELEASE[1], 4.0)):
            print(f"-- {v}, pedal {spec or 'standard'}, lumped_port={lumped_port}, segments={segments}")
            res, rt = compare_binary(v, pedal_spec=spec, pedal=Pedal(**kw) if kw else None, binary=binary,
                                     lumped_port=lumped_port, segments=segments, duration=dur)
            worst = max(r[0] for r in res.values())
            if max_mbar is not None and 1e3 * worst > max_mbar:
                print(f"FAIL: {1e3 * worst:.2f} mbar > {max_mbar} mbar")
                ok = False
            if max_r13_ms is not None and spec is None:
                d = max(abs(rt[0] - rt[2]), abs(rt[1] - rt[3]))
                if not d * 1e3 <= max_r13_ms:
                    print(f"FAIL: R13 times {1e3 * d:.2f} ms apart > {max_r13_ms} ms")
                    ok = False
    return ok


if __name__ == "__main__":
    import argparse
    import sys
    if "--compare-binary" in sys.argv:
        ap = argparse.ArgumentParser(description="physical mode against `airbrake sim`")
        ap.add_argument("--compare-binary", action="store_true")
        ap.add_argument("--binary")
        ap.add_argument("--max-mbar", type=float)
        ap.add_argument("--max-r13-ms", type=float)
        ap.add_argument("--lumped-port", choices=("keep", "drop"), default="keep")
        ap.add_argument("--segments", choices=("model", "file"), default="model")
        a = ap.parse_args()
        sys.exit(0 if check_binary(a.binary, a.max_mbar, a.max_r13_ms, a.lumped_port, a.segments) else 1)
    if "--lines" in sys.argv:
        for v in ("serial", "prototype"):
            for ln in ("delivery", "lumped", "pipes"):
                r = line_timings(v, ln)
                print(f"{v:10s} lines={ln:7s} R13 front {r['front']:.3f} rear {r['rear']:.3f} s; "
                      f"port 21 at 75 % {r['P_21_75']:.3f} s, port 22 {r['P_22_75']:.3f} s")
        sys.exit(0)
    sys.exit(0 if check_binary() else 1)
