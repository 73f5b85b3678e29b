r"""Time-series metrics of the SPHERIC Test 2 probes and gauges, against the experiment.

Definitions (all on a uniform grid of ``RATE`` = 1 kHz, by linear interpolation):

* temporal-noise index of a signal s over [t0, t1]:
  :math:`N = \sqrt{\langle (s_k - \bar s_k)^2 \rangle}`, with :math:`\bar s_k` the centred
  moving average over ``MA_WINDOW`` = 20 ms (21 samples). The average uses samples up to
  10 ms outside [t0, t1] when the signal has them (no edge effect). A slow sine gives
  N ~ 0; white noise of RMS :math:`\sigma` gives :math:`N = \sigma\sqrt{20/21}`.
* RMS error against the experiment over [t0, t1]:
  :math:`E = \sqrt{\langle (s(t_e) - e(t_e))^2\rangle}` at the experiment's own samples
  :math:`t_e` in the window (the simulation interpolated to them).
* time lag: the shift :math:`\tau` in [-``MAX_LAG``, ``MAX_LAG``] that maximises the Pearson
  correlation of :math:`s(t)` and :math:`e(t - \tau)` over the window; :math:`\tau > 0`
  means the simulation is *late*. Also the arrival times: first time a gauge exceeds
  ``ARRIVAL_LEVEL`` (0.02 m), simulation minus experiment.
* peak: the largest raw sample and its time (also after the 20 ms moving average, since one
  spike of a noisy pressure can be the raw maximum).

Gauges have two readings (:mod:`isph_teach.simulation.probes`): ``H2`` is the wetted length, the one to
compare with the experiment's wave gauge; ``H2_top`` is the highest wet level, which counts
airborne spray. Both get the same metrics, against the same experimental series.

Windows (stated in summary.json under ``metric_windows``): pressure RMS error
[0.3, 5] s (the impact on P1 is at 0.39 s in the experiment), heights [0.2, 4.5] s (up to
the wave return), noise index [0.5, 5] s. A window that the run does not cover to the end
is cut at t_end (and ``metric_windows`` says so); a window that starts after t_end is
skipped.
"""
import numpy as np

RATE = 1000.0
MA_WINDOW = 0.020
MAX_LAG = 0.3
ARRIVAL_LEVEL = 0.02
WINDOWS = {"pressure_rms": (0.3, 5.0), "height_rms": (0.2, 4.5), "noise": (0.5, 5.0),
           "lag": (0.2, 4.5)}
PRESSURE = ("P1", "P2", "P3", "P4", "P5", "P6", "P7", "P8")
HEIGHT = ("H1", "H2", "H3", "H4")          # wetted length of each gauge (isph_teach.simulation.probes)
HEIGHT_TOP = tuple(n + "_top" for n in HEIGHT)   # highest wet level of each gauge


def _check(t, s):
    t = np.asarray(t, float)
    s = np.asarray(s, float)
    if t.ndim != 1 or t.shape != s.shape:
        raise ValueError(f"time and signal must be 1-D arrays of one length, got {t.shape} "
                         f"and {s.shape}")
    if len(t) < 2 or np.any(np.diff(t) < 0):
        raise ValueError("time must hold at least two samples in non-decreasing order")
    return t, s


def resample(t, s, t0, t1, rate=RATE):
    """(grid, values): s interpolated linearly at t0, t0 + 1/rate, ... <= t1."""
    t, s = _check(t, s)
    n = int(np.floor((t1 - t0) * rate + 1e-9)) + 1
    grid = t0 + np.arange(n) / rate
    return grid, np.interp(grid, t, s)


def noise_index(t, s, t0, t1, rate=RATE, window=MA_WINDOW):
    """RMS of (s - its centred ``window`` moving average) over [t0, t1], at ``rate``."""
    t, s = _check(t, s)
    half = int(round(0.5 * window * rate))
    a = max(t0 - half / rate, t[0])
    b = min(t1 + half / rate, t[-1])
    grid, v = resample(t, s, a, b, rate)
    if len(v) < 2 * half + 2:
        raise ValueError(f"window [{t0:g}, {t1:g}] s is too short for a "
                         f"{1e3 * window:g} ms moving average")
    kern = np.ones(2 * half + 1) / (2 * half + 1)
    ma = np.convolve(v, kern, mode="valid")
    centre = v[half:len(v) - half]
    tc = grid[half:len(v) - half]
    keep = (tc >= t0 - 1e-9) & (tc <= t1 + 1e-9)
    return float(np.sqrt(np.mean((centre[keep] - ma[keep]) ** 2)))


def rms_error(t, s, t_ref, s_ref, t0, t1):
    """RMS of s - reference at the reference samples in [t0, t1]."""
    t, s = _check(t, s)
    t_ref, s_ref = _check(t_ref, s_ref)
    m = (t_ref >= t0) & (t_ref <= t1)
    if not m.any():
        raise ValueError(f"no reference samples in [{t0:g}, {t1:g}] s")
    return float(np.sqrt(np.mean((np.interp(t_ref[m], t, s) - s_ref[m]) ** 2)))


def time_lag(t, s, t_ref, s_ref, t0, t1, max_lag=MAX_LAG, rate=RATE):
    """Shift tau maximising corr(s(t), ref(t - tau)) on [t0, t1]; tau > 0: s is late."""
    t, s = _check(t, s)
    t_ref, s_ref = _check(t_ref, s_ref)
    grid, v = resample(t, s, t0, t1, rate)
    n = int(round(max_lag * rate))
    best, best_c = 0.0, -np.inf
    v = v - v.mean()
    for k in range(-n, n + 1):
        tau = k / rate
        r = np.interp(grid - tau, t_ref, s_ref)
        r = r - r.mean()
        den = np.sqrt(np.dot(v, v) * np.dot(r, r))
        c = np.dot(v, r) / den if den > 0 else -np.inf
        if c > best_c:
            best, best_c = tau, c
    return float(best), float(best_c)


def arrival_time(t, s, level=ARRIVAL_LEVEL):
    """First time s exceeds ``level`` (nan if never)."""
    t, s = _check(t, s)
    above = np.nonzero(s > level)[0]
    return float(t[above[0]]) if len(above) else float("nan")


def peak(t, s, smooth=False, rate=RATE, window=MA_WINDOW):
    """(value, time) of the maximum; with ``smooth``, of the 20 ms moving average at 1 kHz."""
    t, s = _check(t, s)
    if smooth:
        t, s = resample(t, s, t[0], t[-1], rate)
        k = int(round(window * rate)) // 2 * 2 + 1
        if len(s) >= k:
            s = np.convolve(s, np.ones(k) / k, mode="same")
    i = int(np.argmax(s))
    return float(s[i]), float(t[i])


def _window(key, t_end):
    a, b = WINDOWS[key]
    if t_end <= a:
        return None
    return (a, min(b, t_end))


def experiment():
    """(t, {name: series}) of the SPHERIC Test 2 experiment (FileNotFoundError if absent)."""
    from ..reference import load_reference
    header, data = load_reference("spheric2-experiment")
    out = {}
    for k, col in enumerate(header[1:], start=1):
        out[col.split("_")[0]] = data[:, k]
    return data[:, 0], out


def probe_metrics(probes, history=None, reference=None):
    """summary.json metrics of a spheric2 run.

    ``probes``: dict with 't' and P1..P8, H1..H4 (and H1_top..H4_top) lists (a Result's ``probes``);
    ``history``: a Result's ``history_arrays()`` (not used beyond what the run summary has);
    ``reference``: (t, {name: series}) or None to load the experiment; when the experiment
    is not found, only the reference-free numbers are returned and ``reference`` says why.
    """
    t = np.asarray(probes["t"], float)
    out = {}
    if len(t) < 2:
        out["metrics_note"] = "fewer than two probe samples: no time-series metrics"
        return out
    t_end = float(t[-1])
    windows = {k: _window(k, t_end) for k in WINDOWS}
    out["metric_windows"] = {k: (list(v) if v else None) for k, v in windows.items()}
    cut = [k for k, v in windows.items() if v is not None and v[1] < WINDOWS[k][1]]
    skipped = [k for k, v in windows.items() if v is None]
    if cut or skipped:
        out["metrics_note"] = (f"t_end = {t_end:g} s: windows {cut} cut at t_end, "
                               f"{skipped} skipped (start after t_end)")
    if reference is None:
        try:
            reference = experiment()
        except FileNotFoundError as exc:
            reference = None
            out["reference"] = f"experiment not found, no comparison: {exc}"
    if reference is not None:
        out.setdefault("reference", "Kleefsman et al. 2005 (SPHERIC Test 2 experiment)")
    for name in PRESSURE + HEIGHT + HEIGHT_TOP:
        if name not in probes:
            continue
        ref_name = name.split("_")[0]          # both readings of H2 compare with H2
        s = np.asarray(probes[name], float)
        m = {}
        m["peak"], m["peak_time"] = peak(t, s)
        m["peak_smoothed"], m["peak_smoothed_time"] = peak(t, s, smooth=True)
        if windows["noise"]:
            m["noise_index"] = noise_index(t, s, *windows["noise"])
        key = "pressure_rms" if name.startswith("P") else "height_rms"
        if reference is not None and ref_name in reference[1]:
            te, se = reference[0], reference[1][ref_name]
            inrun = te <= t_end
            e = {}
            e["peak"], e["peak_time"] = peak(te[inrun], se[inrun])
            if windows["noise"]:
                e["noise_index"] = noise_index(te, se, *windows["noise"])
            if windows[key]:
                m["rms_error"] = rms_error(t, s, te, se, *windows[key])
            if name.startswith("H"):
                m["arrival_time"] = arrival_time(t, s)
                e["arrival_time"] = arrival_time(te, se)
                m["arrival_lag"] = m["arrival_time"] - e["arrival_time"]
                if windows["lag"] and windows["lag"][1] - windows["lag"][0] > 2 * MAX_LAG:
                    m["lag_xcorr"], m["lag_xcorr_correlation"] = time_lag(
                        t, s, te, se, *windows["lag"])
            # comparisons only: the experiment's own numbers (e) are not stored, so that no
            # result file carries reference data
            if e["peak"]:
                m["peak_relative_to_experiment"] = m["peak"] / e["peak"] - 1.0
            m["peak_time_lag"] = m["peak_time"] - e["peak_time"]
            if windows["noise"] and e["noise_index"] > 0:
                m["noise_index_over_experiment"] = m["noise_index"] / e["noise_index"]
        out[name] = m
    return out
