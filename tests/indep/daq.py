"""daq.py -- the measurement chain and the data-acquisition habits of the
independent implementation (see brake.py): what happens between the true
pressures and the CSV file a user hands to `airbrake compare --measured`.

Measurement chain (class Chain, per channel, SI):
  lag_s[ch]       first-order sensor lag: tau dy/dt = u - y (exact discrete
                  filter on a fine grid, input linear between its points)
  offset_pa[ch]   calibration offset, gauge:  y = gain * u + offset
  gain[ch]        calibration gain
  skew_s          time skew of the valve-port group (P_21, P_22) against the
                  chamber and tank channels: the port channels read u(t - skew)
DAQ (class Daq): sample rate, white Gaussian noise, an ADC of `adc_bits`
over `range_bar` (quantised to its LSB, clipped to the range), pre-trigger
(the recording starts `pretrigger_s` before the pedal moves), a channel
subset, units (bar, kPa, Pa, psi), separator ',' or ';' (';' with decimal
commas), the time column's name and unit, an optional pedal-travel column.
The CSV carries no hint of the hidden effects.
"""
import math
from dataclasses import dataclass, field

import numpy as np

CHANNELS = ("P_f", "P_r", "P_21", "P_22", "P_tank_f", "P_tank_r")
PORTS = ("P_21", "P_22")
UNIT_PA = {"bar": 1e5, "kPa": 1e3, "Pa": 1.0, "psi": 6894.757, "mbar": 1e2}


@dataclass
class Chain:
    lag_s: dict = field(default_factory=dict)
    offset_pa: dict = field(default_factory=dict)
    gain: dict = field(default_factory=dict)
    skew_s: float = 0.0

    def empty(self):
        return not (any(self.lag_s.values()) or any(self.offset_pa.values())
                    or any(g != 1.0 for g in self.gain.values()) or self.skew_s)


@dataclass
class Daq:
    rate_hz: float = 2000.0
    noise_bar: float = 0.01
    adc_bits: int = 16
    range_bar: tuple = (-1.0, 15.0)
    pretrigger_s: float = 0.1
    duration_s: float = 2.0          # recorded after the pedal starts
    channels: tuple = CHANNELS
    unit: str = "bar"
    sep: str = ","
    time_col: str = "t_s"            # t_s | time [s] | t_ms
    pedal: bool = False
    t_start_s: float = 0.0           # file time of the first sample

    def describe(self):
        return dict(rate_hz=self.rate_hz, noise_bar=self.noise_bar, adc_bits=self.adc_bits,
                    range_bar=list(self.range_bar), pretrigger_s=self.pretrigger_s, duration_s=self.duration_s,
                    channels=list(self.channels), unit=self.unit, sep=self.sep,
                    decimal="," if self.sep == ";" else ".", time_column=self.time_col,
                    pedal_column="pedal_pct" if self.pedal else None, t_start_s=self.t_start_s,
                    t_pedal_file_s=self.t_start_s + self.pretrigger_s)


def lag_filter(t, u, tau):
    """Exact response of tau y' = u - y, starting settled at u[0], to u
    linear between samples (uniform t): the ramp-invariant recursion
    y[k+1] = a y[k] + w1 u[k+1] + w0 u[k], a = exp(-h/tau)."""
    from scipy.signal import lfilter, lfilter_zi
    if tau <= 0:
        return u.copy()
    h = t[1] - t[0]
    a = math.exp(-h / tau)
    w1 = 1.0 - tau / h * (1.0 - a)
    w0 = (1.0 - a) - w1
    b, den = [w1, w0], [1.0, -a]
    y, _ = lfilter(b, den, u, zi=lfilter_zi(b, den) * u[0])
    return y


def measured(truth_fn, chain, daq, dt_fine=2e-5):
    """truth_fn(t_model array) -> {channel: Pa gauge}.  Returns (t_model of the
    samples, {channel: Pa as the sensor reads it, before noise and ADC}).
    A lagged channel is filtered on a fine grid of dt_fine and interpolated."""
    n = int(round((daq.pretrigger_s + daq.duration_s) * daq.rate_hz)) + 1
    ts = -daq.pretrigger_s + np.arange(n) / daq.rate_hz
    lagged = [ch for ch in daq.channels if chain.lag_s.get(ch, 0.0) > 0]
    fine = None
    if lagged:
        t0 = -daq.pretrigger_s - max(0.0, chain.skew_s) - 0.01
        tf = np.arange(t0, daq.duration_s + 0.01 + dt_fine, dt_fine)
        fine = (tf, truth_fn(tf))
    direct = truth_fn(ts)
    shifted = truth_fn(ts - chain.skew_s) if chain.skew_s else direct
    samp = {}
    for ch in daq.channels:
        tt = ts - chain.skew_s if ch in PORTS else ts
        if ch in lagged:
            tf, tru = fine
            u = lag_filter(tf, np.asarray(tru[ch], dtype=float), chain.lag_s[ch])
            u = np.interp(tt, tf, u)
        else:
            u = np.asarray((shifted if ch in PORTS else direct)[ch], dtype=float)
        samp[ch] = chain.gain.get(ch, 1.0) * u + chain.offset_pa.get(ch, 0.0)
    return ts, samp


def adc(v_pa, daq, rng):
    """Noise, then the ADC: quantised to its LSB over range_bar, clipped."""
    v = v_pa / 1e5 + rng.normal(0.0, daq.noise_bar, size=v_pa.shape)
    lo, hi = daq.range_bar
    if daq.adc_bits:
        lsb = (hi - lo) / (2 ** daq.adc_bits - 1)
        v = lo + np.round((np.clip(v, lo, hi) - lo) / lsb) * lsb
    return v * 1e5


def _fmt(x, nd, comma):
    s = f"{x:.{nd}f}"
    return s.replace(".", ",") if comma else s


def write_csv(path, ts, samp, daq, pedal=None, rng=None, title="DAQ export"):
    """Writes the recording; file time = t_start + pretrigger + t_model."""
    rng = rng or np.random.default_rng(0)
    comma = daq.sep == ";"
    tfile = daq.t_start_s + daq.pretrigger_s + ts
    cols = []
    if daq.time_col == "t_ms":
        cols.append(("t_ms", tfile * 1e3, 3))
    else:
        cols.append((daq.time_col, tfile, 6))
    if daq.pedal and pedal is not None:
        cols.append(("pedal_pct", np.round(pedal * 100.0, 1), 1))
    scale = UNIT_PA[daq.unit]
    nd = {"bar": 5, "mbar": 2, "kPa": 3, "Pa": 0, "psi": 4}[daq.unit]
    for ch in daq.channels:
        v = adc(samp[ch], daq, rng) / scale
        cols.append((f"{ch}_{daq.unit}", v, nd))
    with open(path, "w", encoding="utf-8", newline="\n") as fh:
        fh.write(f"# {title}\n")
        fh.write(f"# sample rate {daq.rate_hz:g} Hz; pressures gauge\n")
        fh.write(daq.sep.join(c[0] for c in cols) + "\n")
        n = len(ts)
        strs = [[_fmt(x, c[2], comma) for x in c[1]] for c in cols]
        for i in range(n):
            fh.write(daq.sep.join(s[i] for s in strs) + "\n")
