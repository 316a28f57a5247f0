"""physical.py -- the physically consistent mode of the independent
implementation (brake.py), from README "The physical mode" and the comments
of model/model.h; not from the C code.

  - absolute pressures inside, gauge at the outputs; atmosphere P_atm behind
    every piston (chamber force (P - P_atm) A_b, relay (P_c - P_atm) A_rv)
    and at every exhaust; orifice flow (eqs. 2.10-2.16) either way;
  - FBV: a dual-circuit graduating valve.  The pedal travel sets the port-21
    target by the characteristic curve (vehicle [fbv_curve], else the
    default `airbrake params` prints); port 22's target is that minus the
    predominance P_FBV (this file's reading: both targets follow the pedal,
    so a dead time of one circuit's command delays that circuit only).
    Inlet seat (from the tank) and exhaust seat (to atmosphere) each open in
    proportion to the pressure error, fully at fbv.band;
  - relay valve: balanced, delivery target = control - relay.crack; inlet
    (rear tank -> rear chambers) only while its piston is off the seat,
    exhaust to atmosphere, both in proportion to the error, fully at
    relay.band; the thesis's piston mechanics;
  - chambers start at atmosphere and retract under their return springs;
  - tanks start at the cut-in pressure and drain by their mass balance
    (isothermal); no compressor;
  - lines="lumped" (default, README at a4cecc1): the [pipes] volume less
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
import numpy as np

import brake
from brake import CIRCUITS, FREE, SEATED, Effects, Piston, tube_volume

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


class PhysicalModel(brake.ThesisModel):
    """State: [P_f, x_f, v_f, P_c, x_rv, v_rv, P_r, x_r, v_r, P_tank_f, P_tank_r,
    (P_port_f), (P_port_r)], absolute Pa."""

    mode = "physical"

    def __init__(self, veh, fx=None, pedal=None, lines="lumped", curve=None, line_geometry=None):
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
        if lines not in ("lumped", "none", "pipes"):
            raise ValueError(f"lines: '{lines}' (valid: lumped, none, pipes)")
        self.lines = lines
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
        self.ny = n

    def initial(self):
        y = np.zeros(self.ny)
        for i in (0, 3, 6):
            y[i] = self.patm
        y[9] = y[10] = self.p_tank0
        for c, i in self.i_port.items():
            y[i] = self.patm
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
        p21 = y[self.i_21] if self.i_21 is not None else pc
        e21 = self.target21(t, "rear") - p21
        w21_in = g.orifice(self.cda_fbv * self._open(e21, self.band_fbv), ptr, p21)
        w21_ex = g.orifice(self.cda_fbv_exh * self._open(-e21, self.band_fbv), p21, patm)
        w_c = w21_in - w21_ex                      # into the control node
        if self.i_21 is not None:
            L, D, f = self.control_pipe
            w_c = g.pipe(L, D, f, p21, pc)
            dy[self.i_21] = self.n_rv * g.rt / self.v_port21 * ((w21_in - w21_ex) - w_c)
        w_tank = {"front": 0.0, "rear": w21_in}
        # FBV lower circuit (front) and relay valve (rear), each into its node
        for c, i0 in (("front", 0), ("rear", 6)):
            cd = self.ch[c]
            p_port = y[self.i_port[c]] if c in self.i_port else y[i0]
            if c == "front":
                tgt = max(self.target21(t, "front") - self.p_pred, patm)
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
            if cd["pipe"] is None:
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
        return dict(P_f=pf - patm, P_r=pr - patm, P_21=p21 - patm, P_22=p22 - patm, P_tank_f=y[9] - patm,
                    P_tank_r=y[10] - patm, x_f=y[1], x_r=y[7], x_rv=y[4])

    def pedal(self, t):
        return self.pedal_fn(t)


def compare_binary(vehicle="serial", dt="0.0001", pedal_spec=None, pedal=None, lines="lumped", quiet=False):
    """Max |difference| per channel against `airbrake sim` (physical mode), bar."""
    import os
    import subprocess
    import tempfile
    with tempfile.TemporaryDirectory() as td:
        out = os.path.join(td, "x.csv")
        cmd = [os.path.join(brake.ROOT, "build", "airbrake"), "sim", "--mode", "physical", "--vehicle", vehicle,
               "--dt", dt, "--out", out]
        if pedal_spec:
            cmd += ["--pedal", pedal_spec]
        subprocess.run(cmd, check=True, capture_output=True)
        ref = brake.read_sim_csv(out)
    m = PhysicalModel(brake.load_vehicle(vehicle), pedal=pedal, lines=lines)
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


if __name__ == "__main__":
    import sys
    if "--lines" in sys.argv:
        for v in ("serial", "prototype"):
            for ln in ("lumped", "pipes"):
                r = line_timings(v, ln)
                print(f"{v:10s} lines={ln:7s} R13 front {r['front']:.3f} rear {r['rear']:.3f} s; "
                      f"port 21 at 75 % {r['P_21_75']:.3f} s, port 22 {r['P_22_75']:.3f} s")
        sys.exit(0)
    for v in ("serial", "prototype"):
        compare_binary(v)
