#!/usr/bin/python3
"""cases.py -- the test matrix of measurements for `airbrake diagnose`, made
by the independent implementation (brake.py, daq.py).

CLI (stable):
  /usr/bin/python3 tests/indep/cases.py --out DIR [--quick] [--only SUBSTR] [--list]
    --out DIR     writes DIR/<id>.csv for every case and DIR/manifest.json
    --quick       a subset for development (every kind of case once)
    --only SUBSTR only the cases whose id contains SUBSTR
    --ids A,B,..  only these cases (exact ids, of the whole matrix)
    --list        prints the case ids and exits
    --physical-lines delivery|lumped|pipes
                  the structure of the phys_* cases: "delivery" (default; the
                  physical mode of main after issue 10: the delivery lines
                  of the vehicle files, physical.py lines="delivery", the
                  model's segment counts, a lumped line without the valve's
                  delivery chamber as `airbrake sim` behaves), "lumped" (the
                  physical mode of README at a4cecc1) or "pipes" (one Darcy
                  pipe per line, physical.py's own geometry).  The
                  phys_*_mismatch_lumped* cases are always "lumped" data.
  Deterministic: the same arguments give the same files (fixed seeds).
  Exit 0, or 1 with a message.

manifest.json (stable; "format": 1):
  {"format": 1, "generator": "tests/indep/cases.py", "quick": bool,
   "generation_s": float, "noise_rms_note": str,
   "cases": [ CASE, ... ]}
  CASE:
   "id"             unique name, also the file stem
   "file"           the CSV, relative to the manifest
   "vehicle"        serial | prototype  (built-in vehicle; serial = vehicle 1)
   "mode"           the convention that made the data: "thesis" (the thesis
                    convention of brake.py) | "physical" (physical.py; which
                    structure of it: "structure")
   "structure"      one line saying what that structure is
   "diagnose_mode"  the mode to run `airbrake diagnose --mode` in
   "kind"           none | single | pair | mismatch
   "size"           none | realistic | near_noise (of the hidden effects)
   "hidden"         list of hidden effects, each:
       "effect"     physical name: dead_time | relay_opening | leak |
                    lining_wear | line_volume | pipe_darcy | polytropic |
                    sensor_lag | sensor_offset | sensor_gain | channel_skew
       "circuit"    front | rear (physics effects), null otherwise
       "channels"   the channels it acts on (measurement-chain effects), else null
       "values"     true values, SI, physical names (e.g. {"delay_s": 0.03})
       "registry"   list of alternatives in OUR registry that express it, each
                    {"effect": NAME, "circuit": c|null, "params": {name: SI}}
                    or {"param": "relay.threshold", "value": SI} (a base
                    parameter to refit); names from `airbrake effects` plus
                    the expected new ones (sensor_lag, sensor_offset,
                    sensor_gain / sensor_cal, channel_skew, relay_opening)
       "cli"        the --effect spec for the first registry alternative that
                    ships today (null if none does), true values
   "common_delay"   true when the hidden effects only delay every channel alike
                    (indistinguishable from the trigger without a pedal column:
                    the tool should say so; "adequate" is then accepted; with a
                    pedal column "explained" is expected)
                    A hidden effect with "optional": true is such a delay in a
                    case with other effects: it need not be named.
   "expect"         {"verdict": [acceptable verdicts],
                     "effects": [[registry names accepted for hidden[0]], ...]}
                    (effects required when the verdict is "explained")
   "effect_rms_bar", "effect_max_bar"
                    the hidden effects' own size on the recorded channels,
                    noise-free: RMS / max of (with - without) over all
                    recorded samples (measurement-chain effects included)
   "noise_bar", "rate_hz"  as in daq
   "daq"            rate_hz, noise_bar, adc_bits, range_bar, pretrigger_s,
                    duration_s, channels, unit, sep, decimal, time_column,
                    pedal_column (null or its name), t_start_s, t_pedal_file_s
                    (file time at which the pedal starts moving; the thesis's
                    t = 0, its FBV opens fbv.actuation_time later)
   "seed"           noise seed
Sizes: "realistic" is a size a workshop meets; "near_noise" is chosen so that
effect_rms_bar is within about 0.5-2x noise_bar (read the recorded number).
"""
import argparse
import json
import math
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import brake  # noqa: E402
import daq as daqm  # noqa: E402
import physical  # noqa: E402

# ---------------------------------------------------------------------------
# DAQ profiles (habits of different acquisition systems)

PROFILES = {
    "A": dict(rate_hz=2000.0, noise_bar=0.01, range_bar=(-1.0, 15.0), pretrigger_s=0.10, unit="bar", sep=",",
              time_col="t_s", pedal=True),
    "B": dict(rate_hz=5000.0, noise_bar=0.02, range_bar=(-0.5, 10.0), pretrigger_s=0.25, unit="kPa", sep=";",
              time_col="time [s]", pedal=False, t_start_s=12.5),
    "C": dict(rate_hz=1000.0, noise_bar=0.05, range_bar=(-1.0, 16.0), pretrigger_s=0.05, unit="kPa", sep=",",
              time_col="t_ms", pedal=True, channels=("P_f", "P_r", "P_21", "P_22")),
    "D": dict(rate_hz=2000.0, noise_bar=0.03, range_bar=(-0.5, 12.0), pretrigger_s=0.15, unit="bar", sep=";",
              time_col="t_s", pedal=True, channels=("P_f", "P_r", "P_22")),
    "E": dict(rate_hz=4000.0, noise_bar=0.015, range_bar=(-1.0, 15.0), pretrigger_s=0.3, unit="psi", sep=",",
              time_col="t_s", pedal=False),
}


def make_daq(profile, **over):
    kw = dict(PROFILES[profile])
    kw.update(over)
    if "channels" in kw:
        kw["channels"] = tuple(kw["channels"])
    return daqm.Daq(**kw)


# ---------------------------------------------------------------------------
# hidden effects: physical description -> brake.Effects / daq.Chain + registry

def _veh_threshold(vehicle, mode="thesis"):
    """The relay opening of the vehicle: P_th_rv (thesis) or the crack (physical)."""
    r = brake.load_vehicle(vehicle)["relay"]
    return r["threshold"] if mode == "thesis" else r["crack"]


def hidden(effect, circuit=None, channels=None, **values):
    return dict(effect=effect, circuit=circuit, channels=list(channels) if channels else None, values=values)


def registry_for(h, vehicle, mode):
    """Alternatives in our registry, and the shipped --effect spec."""
    e, c, v = h["effect"], h["circuit"], h["values"]
    if e == "dead_time":
        alts = [dict(effect="transport_delay", circuit=c, params=dict(tau=v["delay_s"]))]
    elif e == "relay_opening":
        p_th = _veh_threshold(vehicle, mode)
        alts = [dict(effect="relay_opening", circuit="rear", params=dict(opening=v["opening_pa"]))]
        if v["opening_pa"] > p_th:
            alts.insert(0, dict(effect="relay_crack", circuit="rear", params=dict(crack=v["opening_pa"] - p_th)))
        alts.append(dict(param="relay.threshold" if mode == "thesis" else "relay.crack", value=v["opening_pa"]))
    elif e == "leak":
        alts = [dict(effect="leak", circuit=c, params=dict(area=v["cda_m2"]))]
    elif e == "lining_wear":
        alts = [dict(effect="lining_wear", circuit=c, params=dict(extra_stroke=v["extra_stroke_m"]))]
    elif e == "line_volume":
        alts = [dict(effect="line_volume", circuit=c, params=dict(volume=v["volume_m3"]))]
        if mode == "physical" and c in ("front", "rear"):
            # brake.py puts the extra volume with the chambers (V0 += V_x / n);
            # our physical line_volume spreads it along the delivery line, so
            # here it is the chambers' dead volume: V0 + V_x / n
            ch = brake.load_vehicle(vehicle)[c]
            alts.append(dict(param=f"{c}_chamber.volume0", value=ch["v0"] + v["volume_m3"] / ch["count"]))
    elif e == "pipe_darcy":
        # our pipe of that diameter and volume with the wall roughness whose
        # fully rough f_r = (2 log10(3.7 D / e))^-2 is this f, and the least
        # K (1: no fittings here).  Only the volume is the same quantity in
        # both: diagnose fits our pipe's diameter, k_loss and roughness
        # together (all three set its friction, and our line keeps the
        # vehicle's count of pipes), so those are not theirs (truth_params)
        vol = math.pi * v["diameter_m"] ** 2 / 4 * v["length_m"]
        eps = 3.7 * v["diameter_m"] * 10 ** (-1.0 / (2.0 * math.sqrt(v["friction_factor"])))
        alts = [dict(effect="pipe_friction", circuit=c, params=dict(k_loss=1.0, diameter=v["diameter_m"], volume=vol,
                                                                    roughness=eps), truth_params=["volume"])]
    elif e == "polytropic":
        alts = [dict(effect="polytropic", circuit=c, params=dict(n=v["n"]))]
    elif e == "sensor_lag":
        alts = [dict(effect="sensor_lag", circuit=None, channels=h["channels"], params=dict(tau=v["tau_s"]))]
    elif e == "sensor_offset":
        alts = [dict(effect="sensor_offset", circuit=None, channels=h["channels"], params=dict(offset=v["offset_pa"])),
                dict(effect="sensor_cal", circuit=None, channels=h["channels"], params=dict(offset=v["offset_pa"],
                                                                                            gain=1.0))]
    elif e == "sensor_gain":
        alts = [dict(effect="sensor_gain", circuit=None, channels=h["channels"], params=dict(gain=v["gain"])),
                dict(effect="sensor_cal", circuit=None, channels=h["channels"], params=dict(offset=0.0,
                                                                                          gain=v["gain"]))]
    elif e == "channel_skew":
        alts = [dict(effect="channel_skew", circuit=None, channels=h["channels"], params=dict(skew=v["skew_s"]))]
    else:
        raise ValueError(e)
    shipped = {"transport_delay", "relay_crack", "leak", "lining_wear", "line_volume", "pipe_friction",
               "polytropic"}
    cli = None
    for a in alts:
        if a.get("effect") in shipped:
            cli = a["effect"] + ":" + ",".join(([f"circuit={a['circuit']}"] if a["circuit"] else [])
                                               + [f"{k}={x:.6g}" for k, x in a["params"].items()])
            break
    return alts, cli


def apply_hidden(hs, vehicle):
    fx = brake.Effects()
    ch = daqm.Chain()
    for h in hs:
        e, c, v = h["effect"], h["circuit"], h["values"]
        if e == "dead_time":
            fx.dead_time_s[c] = v["delay_s"]
        elif e == "relay_opening":
            fx.relay_opening_pa = v["opening_pa"]
        elif e == "leak":
            fx.leak_cda_m2[c] = v["cda_m2"]
        elif e == "lining_wear":
            fx.extra_stroke_m[c] = v["extra_stroke_m"]
        elif e == "line_volume":
            fx.extra_volume_m3[c] = v["volume_m3"]
        elif e == "pipe_darcy":
            fx.pipe[c] = (v["length_m"], v["diameter_m"], v["friction_factor"])
        elif e == "polytropic":
            fx.polytropic_n[c] = v["n"]
        elif e == "sensor_lag":
            for k in h["channels"]:
                ch.lag_s[k] = v["tau_s"]
        elif e == "sensor_offset":
            for k in h["channels"]:
                ch.offset_pa[k] = v["offset_pa"]
        elif e == "sensor_gain":
            for k in h["channels"]:
                ch.gain[k] = v["gain"]
        elif e == "channel_skew":
            ch.skew_s = v["skew_s"]
        else:
            raise ValueError(e)
    return fx, ch


# ---------------------------------------------------------------------------
# the matrix

CHAMBERS = ("P_f", "P_r")
ALLP = ("P_f", "P_r", "P_21", "P_22")


def singles(vehicle, size, mode="thesis"):
    """One hidden effect each, at a realistic or a near-noise size."""
    r = size == "realistic"
    p_th = _veh_threshold(vehicle, mode)
    if mode == "physical":
        # the balanced relay valve's crack pressure (0.1 bar): later 0.4 bar,
        # earlier 0.02 bar (near noise: 0.15 bar)
        early, late = (0.02e5 if r else 0.07e5), (0.4e5 if r else 0.15e5)
    else:
        # thesis: P_th_rv just below P_st; "opens at 0.5 bar, not 6.6" (issue 11)
        early, late = (0.5e5 if r else p_th - 0.1e5), p_th + (0.06e5 if r else 0.02e5)
    s = [
        # near noise: 8 ms (thesis), 5 ms (physical: its delivery lines make a front delay steeper)
        ("dead_time_front", hidden("dead_time", "front", delay_s=0.030 if r else (0.005 if mode == "physical" else 0.008))),
        ("dead_time_rear", hidden("dead_time", "rear", delay_s=0.040 if r else 0.002)),
        ("relay_early", hidden("relay_opening", "rear", opening_pa=early)),
        ("relay_late", hidden("relay_opening", "rear", opening_pa=late)),
        ("leak_front", hidden("leak", "front", cda_m2=4e-7 if r else 4e-8)),
        ("lining_wear_front", hidden("lining_wear", "front", extra_stroke_m=0.006 if r else 0.0005)),
        ("line_volume_front", hidden("line_volume", "front", volume_m3=0.0003 if r else 0.00003)),
        ("pipe_front", hidden("pipe_darcy", "front", length_m=5.0 if r else 0.3, diameter_m=0.008 if r else 0.009,
                              friction_factor=0.03)),
        ("polytropic_front", hidden("polytropic", "front", n=1.3 if r else 1.015)),
        ("sensor_lag", hidden("sensor_lag", channels=ALLP, tau_s=0.030 if r else 0.0015)),
        ("sensor_offset_f", hidden("sensor_offset", channels=("P_f",), offset_pa=0.10e5 if r else 0.02e5)),
        ("sensor_gain_r", hidden("sensor_gain", channels=("P_r",), gain=1.04 if r else 1.004)),
        ("channel_skew", hidden("channel_skew", channels=("P_21", "P_22"), skew_s=0.020 if r else 0.002)),
    ]
    return s


PAIRS = [
    ("lining_wear_front+leak_rear", [hidden("lining_wear", "front", extra_stroke_m=0.006),
                                     hidden("leak", "rear", cda_m2=4e-7)]),
    ("dead_time_rear+line_volume_front", [hidden("dead_time", "rear", delay_s=0.030),
                                          hidden("line_volume", "front", volume_m3=0.0003)]),
    ("pipe_rear+polytropic_front", [hidden("pipe_darcy", "rear", length_m=5.0, diameter_m=0.008,
                                           friction_factor=0.03),
                                    hidden("polytropic", "front", n=1.3)]),
    ("relay_early+sensor_lag", [hidden("relay_opening", "rear", opening_pa=0.5e5),
                                hidden("sensor_lag", channels=ALLP, tau_s=0.030)]),
    ("sensor_offset_f+lining_wear_rear", [hidden("sensor_offset", channels=("P_f",), offset_pa=0.10e5),
                                          hidden("lining_wear", "rear", extra_stroke_m=0.006)]),
    ("channel_skew+dead_time_rear", [hidden("channel_skew", channels=("P_21", "P_22"), skew_s=0.020),
                                     hidden("dead_time", "rear", delay_s=0.040)]),
]

# which DAQ profile a single effect is recorded with (the effect must be
# visible on the channels the profile records)
SINGLE_PROFILE = {
    "dead_time_front": "A", "dead_time_rear": "A", "relay_early": "C", "relay_late": "A", "leak_front": "E",
    "lining_wear_front": "D", "line_volume_front": "B", "pipe_front": "A", "polytropic_front": "E",
    "sensor_lag": "A", "sensor_offset_f": "B", "sensor_gain_r": "A", "channel_skew": "B",
}


PHYSICAL_LINES = ["delivery"]        # --physical-lines
LUMPED_PORT = "keep"                 # lines="delivery": a lumped line keeps the valve's delivery chamber (tests/indep/README.md)


def build_cases(quick=False):
    cases = []
    seed = 1000

    def add(cid, vehicle, hs, kind, size, profile, diagnose_mode="thesis", common_delay=False, mode="thesis",
            lines=None, **daq_over):
        nonlocal seed
        seed += 1
        cases.append(dict(id=cid, vehicle=vehicle, hidden=hs, kind=kind, size=size, profile=profile,
                          daq_over=daq_over, mode=mode, diagnose_mode=diagnose_mode, seed=seed,
                          common_delay=common_delay, lines=lines or PHYSICAL_LINES[0]))

    for v in ("serial", "prototype"):
        add(f"{v}_none_A", v, [], "none", "none", "A")
        add(f"{v}_none_B", v, [], "none", "none", "B")
    if not quick:
        add("serial_none_C", "serial", [], "none", "none", "C")
        add("prototype_none_E", "prototype", [], "none", "none", "E")
    for v in ("serial", "prototype"):
        for name, h in singles(v, "realistic"):
            if quick and name not in ("dead_time_front", "relay_early", "sensor_lag", "lining_wear_front"):
                continue
            if quick and v == "prototype" and name != "lining_wear_front":
                continue
            add(f"{v}_{name}", v, [h], "single", "realistic", SINGLE_PROFILE[name],
                common_delay=(name == "dead_time_rear"))
    if not quick:
        # thesis convention: the front valve waits for P_rv > P_FBV, so a dead
        # time of the rear command delays both circuits alike -- a common
        # delay, which without a pedal channel is the trigger (issue 11)
        add("serial_dead_time_rear_nopedal", "serial", [hidden("dead_time", "rear", delay_s=0.040)], "single",
            "realistic", "B", common_delay=True)
        for i, (name, h) in enumerate(singles("serial", "near_noise")):
            v = "serial" if i % 2 == 0 else "prototype"
            h = singles(v, "near_noise")[i][1]
            add(f"{v}_{name}_small", v, [h], "single", "near_noise", "A")
    for i, (name, hs) in enumerate(PAIRS):
        if quick and i > 0:
            continue
        v = "prototype" if i % 2 == 0 else "serial"
        add(f"{v}_pair_{name}", v, hs, "pair", "realistic", "A" if i % 2 == 0 else "B")
    for v in ("serial", "prototype"):
        add(f"{v}_mismatch_none", v, [], "mismatch", "none", "A", diagnose_mode="physical")
        if not quick:
            add(f"{v}_mismatch_lining_wear_front", v, [hidden("lining_wear", "front", extra_stroke_m=0.006)],
                "mismatch", "realistic", "B", diagnose_mode="physical")
    # the physical mode (physical.py, --physical-lines: by default the
    # delivery lines of main after issue 10)
    P = dict(mode="physical", diagnose_mode="physical")
    for v in ("serial", "prototype"):
        if quick and v == "prototype":
            continue
        add(f"phys_{v}_none_A", v, [], "none", "none", "A", **P)
        if not quick:
            add(f"phys_{v}_none_B", v, [], "none", "none", "B", **P)
    proto = ("dead_time_rear", "relay_late", "lining_wear_front", "leak_front", "sensor_lag", "sensor_offset_f",
             "channel_skew")
    for v in ("serial", "prototype"):
        for name, h in singles(v, "realistic", "physical"):
            if v == "prototype" and name not in proto:
                continue
            if quick and (v == "prototype" or name not in ("lining_wear_front", "relay_early")):
                continue
            if name == "pipe_front" and PHYSICAL_LINES[0] != "lumped":
                continue                # the lines are pipes already
            # the physical relay can open at most 0.1 bar earlier (crack 0.1 -> 0): record it quietly
            prof = "A" if name == "relay_early" else SINGLE_PROFILE[name]
            add(f"phys_{v}_{name}", v, [h], "single", "realistic", prof, **P)
    if not quick:
        for i, (name, h) in enumerate(singles("serial", "near_noise", "physical")):
            if name in ("dead_time_front", "relay_early", "leak_front", "lining_wear_front", "sensor_lag"):
                add(f"phys_serial_{name}_small", "serial", [h], "single", "near_noise", "A", **P)
        add("phys_serial_pair_lining_wear_front+leak_rear", "serial",
            [hidden("lining_wear", "front", extra_stroke_m=0.006), hidden("leak", "rear", cda_m2=4e-7)],
            "pair", "realistic", "A", **P)
        add("phys_prototype_pair_dead_time_rear+sensor_offset_f", "prototype",
            [hidden("dead_time", "rear", delay_s=0.040), hidden("sensor_offset", channels=("P_f",), offset_pa=0.1e5)],
            "pair", "realistic", "B", **P)
    for v in ("serial", "prototype"):
        if quick and v == "prototype":
            continue
        add(f"phys_{v}_mismatch_none", v, [], "mismatch", "none", "A", mode="physical", diagnose_mode="thesis")
    # data of the old physical structure (README at a4cecc1: no delivery
    # lines, [pipes] lumped with the chambers) diagnosed in today's physical mode
    if PHYSICAL_LINES[0] != "lumped":
        for v in ("serial", "prototype"):
            if quick and v == "prototype":
                continue
            add(f"phys_{v}_mismatch_lumped_none", v, [], "mismatch", "none", "A" if v == "serial" else "B",
                mode="physical", diagnose_mode="physical", lines="lumped")
        if not quick:
            add("phys_serial_mismatch_lumped_lining_wear_front", "serial",
                [hidden("lining_wear", "front", extra_stroke_m=0.006)], "mismatch", "realistic", "D",
                mode="physical", diagnose_mode="physical", lines="lumped")
    return cases


# ---------------------------------------------------------------------------
# generation

_BASE = {}


STRUCTURE = {
    "thesis": "thesis convention (brake.ThesisModel; thesis-notes.md)",
    "delivery": "physical mode with the delivery lines of the vehicle files as main after issue 10 "
                "(physical.PhysicalModel, lines='delivery', the model's segment counts, lumped_port='keep'); "
                "R13 ramp pedal, full travel over 0.2 s from t = 0, held",
    "lumped": "physical mode as README at a4cecc1 (physical.PhysicalModel, lines='lumped'): [pipes] lumped "
              "with the chambers, no delivery lines; R13 ramp pedal, full travel over 0.2 s from t = 0, held",
    "pipes": "physical mode with one Darcy pipe per line (physical.PhysicalModel, lines='pipes', its own "
             "geometry); R13 ramp pedal",
}


def _structure(case):
    return STRUCTURE["thesis" if case["mode"] == "thesis" else case["lines"]]


def _trajectory(vehicle, fx, t_end, mode, lines):
    veh = brake.load_vehicle(vehicle)
    if mode == "thesis":
        model = brake.ThesisModel(veh, fx)
    else:
        model = physical.PhysicalModel(veh, fx, lines=lines, lumped_port=LUMPED_PORT)
    return model, brake.simulate(model, t_end=t_end)


def generate(case, outdir):
    vehicle = case["vehicle"]
    d = make_daq(case["profile"], **case["daq_over"])
    fx, chain = apply_hidden(case["hidden"], vehicle)
    t_end = d.duration_s + 0.05
    model, tr = _trajectory(vehicle, fx, t_end, case["mode"], case["lines"])
    ts, samp = daqm.measured(tr.outputs, chain, d)
    # the effects' own size: the same recording without them, noise-free
    key = (vehicle, case["mode"], case["lines"], d.pretrigger_s, d.duration_s, d.rate_hz)
    if key not in _BASE:
        m0, tr0 = _trajectory(vehicle, brake.Effects(), t_end, case["mode"], case["lines"])
        _BASE[key] = daqm.measured(tr0.outputs, daqm.Chain(), daqm.Daq(**{**d.__dict__, "channels": daqm.CHANNELS}))
    base = _BASE[key][1]
    diffs = np.concatenate([samp[c] - base[c] for c in d.channels]) / 1e5
    rng = np.random.default_rng(case["seed"])
    fname = case["id"] + ".csv"
    pedal = model.pedal(ts)
    daqm.write_csv(os.path.join(outdir, fname), ts, samp, d, pedal=pedal, rng=rng,
                   title=f"test bench recording, vehicle {vehicle}")
    hs = []
    expect_fx = []
    for h in case["hidden"]:
        alts, cli = registry_for(h, vehicle, case["mode"])
        # thesis convention: the front valve waits for P_rv > P_FBV, so a
        # rear dead time delays every channel alike; without a pedal column
        # that is the trigger (the tool says so), not a finding
        hidden_delay = (case["mode"] == "thesis" and h["effect"] == "dead_time" and h["circuit"] == "rear"
                        and not d.pedal)
        hs.append(dict(h, registry=alts, cli=cli, optional=hidden_delay))
        expect_fx.append(sorted({a.get("effect") or a.get("param") for a in alts}))
    if case["kind"] == "mismatch":
        verdict = ["unexplained"]
    elif case["kind"] == "none":
        verdict = ["adequate"]
    elif case["size"] == "near_noise" or (case["common_delay"] and not d.pedal):
        verdict = ["adequate", "explained"]
    else:
        verdict = ["explained"]
    return dict(id=case["id"], file=fname, vehicle=vehicle, mode=case["mode"], structure=_structure(case),
                diagnose_mode=case["diagnose_mode"],
                kind=case["kind"], size=case["size"], hidden=hs,
                expect=dict(verdict=verdict, effects=expect_fx), common_delay=case["common_delay"],
                effect_rms_bar=float(np.sqrt(np.mean(diffs ** 2))), effect_max_bar=float(np.max(np.abs(diffs))),
                noise_bar=d.noise_bar, rate_hz=d.rate_hz, daq=d.describe(), seed=case["seed"])


def main(argv=None):
    ap = argparse.ArgumentParser(description="independent test measurements for airbrake diagnose")
    ap.add_argument("--out", help="output directory")
    ap.add_argument("--quick", action="store_true", help="a subset for development")
    ap.add_argument("--only", default=None, help="only case ids containing this")
    ap.add_argument("--ids", default=None, help="only these case ids (comma-separated, exact; of the whole matrix)")
    ap.add_argument("--list", action="store_true", help="list the case ids")
    ap.add_argument("--physical-lines", choices=("delivery", "lumped", "pipes"), default="delivery",
                    help="structure of the phys_* cases")
    a = ap.parse_args(argv)
    PHYSICAL_LINES[0] = a.physical_lines
    cases = build_cases(a.quick)
    if a.only:
        cases = [c for c in cases if a.only in c["id"]]
    if a.ids:
        want = a.ids.split(",")
        unknown = sorted(set(want) - {c["id"] for c in cases})
        if unknown:
            print("cases.py: --ids: no case " + ", ".join(unknown) + " (see --list)", file=sys.stderr)
            return 1
        cases = [c for c in cases if c["id"] in want]
    if a.list:
        for c in cases:
            print(c["id"])
        return 0
    if not a.out:
        print("cases.py: --out DIR is required", file=sys.stderr)
        return 1
    os.makedirs(a.out, exist_ok=True)
    t0 = time.process_time()
    w0 = time.time()
    entries = []
    for c in cases:
        e = generate(c, a.out)
        entries.append(e)
        print(f"{e['id']:48s} effect rms {e['effect_rms_bar']:8.4f} bar, max {e['effect_max_bar']:7.4f}, "
              f"noise {e['noise_bar']:.3f}")
    cpu = time.process_time() - t0
    man = dict(format=1, generator="tests/indep/cases.py", quick=a.quick, generation_s=round(cpu, 2),
               noise_rms_note="effect_rms_bar: size of the hidden effects on the recorded channels, noise-free",
               cases=entries)
    with open(os.path.join(a.out, "manifest.json"), "w", encoding="utf-8") as fh:
        json.dump(man, fh, indent=1)
        fh.write("\n")
    print(f"{len(entries)} cases in {a.out}: {cpu:.1f} s CPU, {time.time() - w0:.1f} s wall")
    return 0


if __name__ == "__main__":
    sys.exit(main())
