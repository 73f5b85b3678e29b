"""Peer suite: our delta-isph dam break against PySPH 1.0b2's SISPH on the same case.

PySPH runs in its own virtual environment, ``<repo>/.peer-venv`` (made on request with
``--setup-peer``: ``pip install --pre pysph==1.0b2`` and its build needs); its compile
cache (``~/.pysph``, ``~/.compyle``) is kept there too, by giving the PySPH processes
``HOME=<venv>/home``. PySPH's case: ``pysph run dam_break_2d --scheme sisph --tf 0.7
--openmp`` (column 1 m x 2 m, tank 4 m, dx = 0.03 m). Ours: ``dambreak --resolution 33
--set column_width=1 --set tank_length=4 --t-end 0.7`` (dx = 1/33 m), delta-isph at several
PPE tolerances. Each code is warmed once (a short run compiles it), then timed with
``time.perf_counter`` in the same invocation. PySPH's SISPH stops its Jacobi PPE after a
couple of sweeps per step; ours reports its PPE residual.

Both fronts are defined alike: leading fluid edge (largest particle x among the fluid
within 0.5 a of the floor, + dx/2) measured from the wall behind the column, Z = x / a,
T = t sqrt(2 g / a); and compared with Martin & Moyce 2.25 in (largest |relative|
difference, T <= 2.8) and with Koshizuka & Oka's MPS front (largest |dZ|, T <= 2.8).
Writes ``peer.csv``, ``peer_front.csv`` and ``peer.png`` under ``--out``.
"""
import csv
import json
import math
import os
import shutil
import subprocess
import sys
import time

import numpy as np

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
DEFAULT_VENV = os.path.join(REPO, ".peer-venv")
PYSPH_SPEC = "pysph==1.0b2"
BUILD_NEEDS = ["setuptools", "wheel", "cython", "numpy", "mako", "matplotlib"]  # matplotlib: the
# example's post_process plots
A, G, T_END, RESOLUTION = 1.0, 9.81, 0.7, 33
WAIT = 300.0     # seconds to wait for idle cores before each timed run
PARAMS = {"column_width": A, "tank_length": 4.0}
PYSPH_CMD = ["dam_break_2d", "--scheme", "sisph", "--openmp"]
PYSPH_OUTPUT = ["--pfreq", "20"]   # a file every 20 steps (its default: 100) for the front
COLUMNS = ("code", "scheme", "tolerance", "cfl", "threads", "particles", "dx", "steps",
           "wall_seconds", "loop_seconds", "seconds_per_simulated_second",
           "loop_seconds_per_simulated_second", "ppe_iterations_mean",
           "ppe_residual_mean", "ppe_residual_max", "front_vs_martin_moyce_relative_max",
           "front_vs_mps_max_abs_dZ", "busy_before")


class PeerUnavailable(RuntimeError):
    """PySPH could not be installed or run; the message says what failed and what to try."""


# ---- the peer environment -------------------------------------------------------------
def venv_python(venv):
    return os.path.join(venv, "bin", "python")


def pysph_env(venv, threads=None):
    """Environment for PySPH processes: compile cache under ``<venv>/home``."""
    env = dict(os.environ, HOME=os.path.join(venv, "home"))
    env["OMP_NUM_THREADS"] = str(threads or os.cpu_count() or 1)
    env.pop("PYTHONPATH", None)
    os.makedirs(env["HOME"], exist_ok=True)
    return env


def _check(cmd, what, hint, **kw):
    p = subprocess.run(cmd, capture_output=True, text=True, **kw)
    if p.returncode != 0:
        tail = "\n".join((p.stdout + p.stderr).strip().splitlines()[-15:])
        raise PeerUnavailable(f"{what} failed (exit {p.returncode}): {' '.join(cmd)}\n"
                              f"{tail}\nTry: {hint}")
    return p


def has_pysph(venv):
    py = venv_python(venv)
    return os.path.isfile(py) and subprocess.run(
        [py, "-c", "import pysph"], capture_output=True, env=pysph_env(venv)).returncode == 0


def ensure_pysph_venv(venv=DEFAULT_VENV, install=True):
    """Python of a venv with PySPH 1.0b2; made (``install=True``) if missing."""
    if has_pysph(venv):
        return venv_python(venv)
    if not install:
        raise PeerUnavailable(f"no PySPH environment at {venv}; make it with "
                              f"`python -m isph_teach.bench peer --setup-peer`")
    hint = (f"remove {venv} and rerun with --setup-peer; a C/C++ compiler (gcc, g++) and "
            f"network access to PyPI are needed")
    if not os.path.isfile(venv_python(venv)):
        _check([sys.executable, "-m", "venv", venv], "making the virtual environment", hint)
    pip = [venv_python(venv), "-m", "pip", "install", "-q"]
    _check(pip + ["-U"] + BUILD_NEEDS, "installing PySPH's build needs", hint)
    _check(pip + ["--pre", PYSPH_SPEC], f"pip install --pre {PYSPH_SPEC}", hint,
           env=pysph_env(venv))
    if not has_pysph(venv):
        raise PeerUnavailable(f"PySPH installed in {venv} but does not import; {hint}")
    return venv_python(venv)


def run_pysph(python, venv, out_dir, tf, extra=()):
    """Run PySPH's dam_break_2d (SISPH, OpenMP) to ``tf``; wall seconds of the process."""
    cmd = [os.path.join(os.path.dirname(python), "pysph"), "run"]
    cmd += PYSPH_CMD + ["--tf", str(tf), "-d", out_dir] + list(extra)
    shutil.rmtree(out_dir, ignore_errors=True)      # no files of an earlier run
    t0 = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True, env=pysph_env(venv))
    wall = time.perf_counter() - t0
    with open(os.path.join(out_dir + ".log"), "w") as fh:
        fh.write(p.stdout + p.stderr)
    if p.returncode != 0:
        tail = "\n".join((p.stdout + p.stderr).strip().splitlines()[-15:])
        raise PeerUnavailable(f"PySPH run failed (exit {p.returncode}): {' '.join(cmd)}\n{tail}")
    return wall


# Run with the peer venv's python: per output file, t and the front data (stdout: JSON).
HELPER = r"""
import json, sys
import numpy as np
from pysph.solver.utils import get_files, load
files = get_files(sys.argv[1])
a = float(sys.argv[2])
out = dict(t=[], xmax=[], count=[])
for i, f in enumerate(files):
    d = load(f)
    fl = d["arrays"]["fluid"]
    x, y = np.asarray(fl.get("x")), np.asarray(fl.get("y"))
    if i == 0:
        ux = np.unique(np.round(x, 9))
        out.update(n=int(len(x)), dx=float(np.median(np.diff(ux))), x0=float(x.min()),
                   y0=float(y.min()), width=float(x.max() - x.min()),
                   height=float(y.max() - y.min()))
        s = d["arrays"].get("solid") or d["arrays"].get("boundary")
        if s is not None:
            out["solid_x"] = [float(np.min(s.get("x"))), float(np.max(s.get("x")))]
    low = y < out["y0"] + 0.5 * a
    out["t"].append(float(d["solver_data"]["t"]))
    out["count"].append(int(d["solver_data"].get("count", -1)))
    out["xmax"].append(float(x[low].max()) if low.any() else float("nan"))
print(json.dumps(out))
"""


def pysph_front(python, venv, out_dir, a=A):
    """Front data of a PySPH output directory (dict of the HELPER's JSON)."""
    p = _check([python, "-c", HELPER, out_dir, str(a)], "reading PySPH's output",
               "check the run's log beside its output directory", env=pysph_env(venv))
    return json.loads(p.stdout.strip().splitlines()[-1])


# ---- fronts and errors -------------------------------------------------------------------
def front_series(t, xmax, x_wall, dx, a=A, g=G):
    """(T, Z) from times and largest fluid x: x_front = xmax + dx/2 - x_wall."""
    t, xmax = np.asarray(t, float), np.asarray(xmax, float)
    return t * math.sqrt(2.0 * g / a), (xmax + 0.5 * dx - x_wall) / a


def front_errors(T, Z, t_max=2.8):
    """(max |relative| vs Martin & Moyce 2.25 in, max |dZ| vs K&O MPS), T <= t_max."""
    from ..scenes.reference import front_comparison
    mm = front_comparison(np.asarray(T), np.asarray(Z), "martin-moyce-2.25in", t_max=t_max)
    mps = front_comparison(np.asarray(T), np.asarray(Z), "koshizuka-oka-mps", t_max=t_max)
    big = lambda v: float(np.max(np.abs(v))) if len(v) else math.nan  # noqa: E731
    return big(mm["relative"]), big(mps["difference"])


def settings(rtols, cfls, default_cfl=0.3):
    """Our (rtol, cfl) points: every tolerance at the default CFL, then the larger CFLs at
    the loosest tolerance (the time step is ours to choose, as PySPH chose its 1 ms)."""
    pts = [(r, default_cfl) for r in rtols]
    pts += [(max(rtols), c) for c in cfls if c != default_cfl]
    return pts


def choose(ours, peer):
    """Fastest of our rows with both front errors no worse than the peer's (or None)."""
    ok = [r for r in ours if r["front_vs_martin_moyce_relative_max"]
          <= peer["front_vs_martin_moyce_relative_max"] + 1e-12
          and r["front_vs_mps_max_abs_dZ"] <= peer["front_vs_mps_max_abs_dZ"] + 1e-12]
    return min(ok, key=lambda r: r["wall_seconds"]) if ok else None


# ---- a quiet machine ----------------------------------------------------------------------
def cpu_busy(seconds=1.0):
    """Fraction of all cores busy over ``seconds`` (from /proc/stat; nan elsewhere)."""
    def sample():
        with open("/proc/stat") as fh:
            v = [float(x) for x in fh.readline().split()[1:]]
        return sum(v), v[3] + v[4]          # total, idle + iowait
    try:
        t0, i0 = sample()
        time.sleep(seconds)
        t1, i1 = sample()
    except OSError:
        return math.nan
    return 1.0 - (i1 - i0) / max(t1 - t0, 1e-9)


def wait_for_quiet(max_wait, threshold=0.1):
    """Wait up to ``max_wait`` s for the other processes to leave the cores idle (busy <
    threshold over 2 s); returns the busy fraction last seen, recorded with each timing."""
    t0 = time.monotonic()
    busy = cpu_busy(2.0)
    while busy > threshold and time.monotonic() - t0 < max_wait:
        busy = cpu_busy(2.0)
    if busy > threshold:
        print(f"warning: cores {100 * busy:.0f} % busy with other work; timing anyway",
              file=sys.stderr, flush=True)
    return busy


# ---- our runs ---------------------------------------------------------------------------
def run_ours(rtol, threads, t_end=T_END, repeats=1, cfl=0.3):
    """Our row at PPE tolerance ``rtol`` and CFL ``cfl``: the fastest of ``repeats`` runs
    (the runs themselves are deterministic)."""
    rows = [_run_ours(rtol, threads, t_end, cfl) for _ in range(repeats)]
    for r in rows:
        print(f"ours rtol {rtol:g}, cfl {cfl:g}, {threads} threads: {r['wall_seconds']:.1f} s, "
              f"cores busy before {100 * r['busy_before']:.0f} %", flush=True)
    return min(rows, key=lambda r: r["wall_seconds"])


def _run_ours(rtol, threads, t_end, cfl=0.3):
    import numba
    from ..solvers.linear import SolverSettings
    from ..schemes import make_scheme
    from ..simulation.loop import run
    from ..schemes.timestep import TimeStepRule
    numba.set_num_threads(threads)
    busy = wait_for_quiet(WAIT) if t_end > 0.05 else math.nan
    scheme = make_scheme("delta-isph", solver=SolverSettings(rtol=rtol))
    t0 = time.perf_counter()
    r = run("dambreak", scheme, resolution=RESOLUTION, params=PARAMS, t_end=t_end,
            timestep=TimeStepRule(cfl=cfl))
    wall = time.perf_counter() - t0
    h = r.history_arrays()
    T, Z = np.asarray(r.series["T"]), np.asarray(r.series["Z"])
    mm, mps = front_errors(T, Z)
    return dict(code="isph_teach", scheme="delta-isph", tolerance=rtol, cfl=cfl,
                threads=threads,
                particles=int(r.state.n_fluid), dx=A / RESOLUTION, steps=len(r.history),
                wall_seconds=wall, loop_seconds=r.wall_seconds,
                seconds_per_simulated_second=wall / r.state.t,
                loop_seconds_per_simulated_second=r.wall_seconds / r.state.t,
                ppe_iterations_mean=float(np.mean(h["ppe_iterations"])),
                ppe_residual_mean=float(np.mean(h["ppe_residual"])),
                ppe_residual_max=float(np.max(h["ppe_residual"])),
                front_vs_martin_moyce_relative_max=mm, front_vs_mps_max_abs_dZ=mps,
                busy_before=busy, T=T, Z=Z,
                unconverged=int(np.sum(~h["ppe_converged"].astype(bool))))


def run_peer(python, venv, work, t_end=T_END, repeats=1):
    """PySPH's row: warmed once, then the fastest of ``repeats`` timed runs."""
    os.makedirs(work, exist_ok=True)
    run_pysph(python, venv, os.path.join(work, "warm"), 0.01, PYSPH_OUTPUT)   # compiles
    out = os.path.join(work, "run")
    best = None
    for _ in range(repeats):
        busy = wait_for_quiet(WAIT)
        wall = run_pysph(python, venv, out, t_end, PYSPH_OUTPUT)
        with open(os.path.join(out, "dam_break_2d.info")) as fh:
            loop = float(json.load(fh)["cpu_time"])     # PySPH's "Run took" (solver loop)
        print(f"pysph run: {wall:.1f} s (loop {loop:.1f} s), cores busy before "
              f"{100 * busy:.0f} %", flush=True)
        if best is None or wall < best[0]:
            best = (wall, loop, busy)
    wall, loop, busy = best
    d = pysph_front(python, venv, out)
    x_wall = d["x0"] - 0.5 * d["dx"]
    T, Z = front_series(d["t"], d["xmax"], x_wall, d["dx"])
    mm, mps = front_errors(T, Z)
    row = dict(code="pysph-1.0b2", scheme="sisph", tolerance="~2 Jacobi sweeps",
               cfl="fixed dt",
               threads=int(pysph_env(venv)["OMP_NUM_THREADS"]), particles=d["n"],
               dx=d["dx"], steps=max(d["count"]), wall_seconds=wall, loop_seconds=loop,
               seconds_per_simulated_second=wall / d["t"][-1],
               loop_seconds_per_simulated_second=loop / d["t"][-1], ppe_iterations_mean="",
               ppe_residual_mean="", ppe_residual_max="",
               front_vs_martin_moyce_relative_max=mm, front_vs_mps_max_abs_dZ=mps,
               busy_before=busy, T=T, Z=Z)
    return row, d


# ---- outputs ----------------------------------------------------------------------------
def write_fronts(rows, path):
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(("code", "tolerance", "cfl", "threads", "T", "Z"))
        for r in rows:
            T, Z = r["T"], r["Z"]
            keep = np.r_[True, np.diff(np.floor(T / 0.05)) > 0]   # one per 0.05 of T
            for t, z in zip(T[keep], Z[keep]):
                w.writerow((r["code"], r["tolerance"], r["cfl"], r["threads"], f"{t:.4f}",
                            f"{z:.4f}"))


def plot(rows, path):
    import matplotlib.pyplot as plt
    from ..scenes.reference import load_reference
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 4))
    for name, mk in (("martin-moyce-2.25in", "ko"), ("koshizuka-oka-experiment", "s"),
                     ("koshizuka-oka-mps", "^")):
        try:
            _, d = load_reference(name)
            ax.plot(d[:, 0], d[:, 1], mk, mfc="none", label=name)
        except FileNotFoundError:
            pass
    for r in rows:
        ax.plot(r["T"], r["Z"], label=f"{r['code']} {r['scheme']} tol {r['tolerance']} "
                f"cfl {r['cfl']} ({r['threads']} thr)")
    ax.set_xlim(0, 3.3)
    ax.set_ylim(0.9, 5)
    ax.set_xlabel("T = t sqrt(2g/a)")
    ax.set_ylabel("Z = x/a")
    ax.legend(fontsize=6)
    labels = [f"{r['code']}\n{r['tolerance']}\ncfl {r['cfl']}\n{r['threads']} thr"
              for r in rows]
    bx.bar(range(len(rows)), [r["seconds_per_simulated_second"] for r in rows])
    bx.set_xticks(range(len(rows)), labels, fontsize=6)
    bx.set_ylabel("wall seconds per simulated second")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(args):
    from .machine import describe
    from .results import fmt, header, write_csv
    venv = args.peer_venv or DEFAULT_VENV
    try:
        python = ensure_pysph_venv(venv, install=args.setup_peer)
    except PeerUnavailable as e:
        print(f"peer suite skipped: {e}", file=sys.stderr)
        return 0 if not args.setup_peer else 1
    os.makedirs(args.out, exist_ok=True)
    machine = describe()     # before the runs: the code they ran
    t_end = 0.07 if args.quick else T_END
    rtols = args.rtols or ([1e-4] if args.quick else [1e-8, 1e-4, 1e-2])
    threads = machine["numba_threads"]
    load = os.getloadavg()[0]
    print(f"load average before the runs: {load:.2f}", flush=True)
    try:
        peer, info = run_peer(python, venv, os.path.join(venv, "runs"), t_end, args.repeats)
    except PeerUnavailable as e:
        print(f"peer suite: {e}", file=sys.stderr)
        return 1
    print(f"pysph: {peer['wall_seconds']:.1f} s, {peer['particles']} fluid, dx "
          f"{peer['dx']:.4g}, {peer['steps']} steps, {len(info['t'])} outputs", flush=True)
    _run_ours(1e-4, threads, t_end=0.01)                  # warm: compiles, once
    cfls = args.cfls or ([] if args.quick else [0.6, 1.0])
    ours = [run_ours(rtol, threads, t_end, args.repeats, cfl)
            for rtol, cfl in settings(rtols, cfls)]
    matched = choose(ours, peer)
    best = matched or min(ours, key=lambda r: r["front_vs_martin_moyce_relative_max"])
    if threads != 1:
        ours.append(run_ours(best["tolerance"], 1, t_end, args.repeats, best["cfl"]))
    rows = [peer] + ours
    ratio = peer["seconds_per_simulated_second"] / best["seconds_per_simulated_second"]
    loop_ratio = (peer["loop_seconds_per_simulated_second"]
                  / best["loop_seconds_per_simulated_second"])
    lines = header("peer suite", machine, args.argv,
                   f"load before {load:.2f}; each timing the fastest of {args.repeats} after "
                   f"waiting up to {WAIT:g} s for idle cores (busy_before: fraction of the "
                   f"cores busy just before)") + [
              f"pysph: {' '.join(PYSPH_CMD + PYSPH_OUTPUT)} --tf {t_end}; fixed dt "
              f"{info['t'][-1] / max(info['count']):.3g} s; fluid x0 {info['x0']:.4g} y0 "
              f"{info['y0']:.4g}; particle centres span {info['width']:.4g} x "
              f"{info['height']:.4g} m, i.e. {info['width'] + info['dx']:.4g} x "
              f"{info['height'] + info['dx']:.4g} m "
              f"of fluid at spacing {info['dx']:.4g} m ({info['n']} particles)",
              f"ours: dambreak resolution {RESOLUTION} column_width 1 tank_length 4 t_end "
              f"{t_end}",
              f"ratio pysph/ours per simulated second at tolerance {best['tolerance']:g}, "
              f"cfl {best['cfl']:g} ({best['threads']} threads): {ratio:.2f} by wall time, {loop_ratio:.2f} by "
              f"time-loop time (> 1: ours faster)"
              + ("" if matched else "; NO tolerance of ours matched PySPH's front errors, "
                 "this is the most accurate of ours")]
    write_csv(os.path.join(args.out, "peer.csv"), COLUMNS, rows, lines)
    write_fronts(rows, os.path.join(args.out, "peer_front.csv"))
    plot(rows, os.path.join(args.out, "peer.png"))
    for line in lines[3:]:
        print(line)
    for r in rows:
        print("  " + ", ".join(f"{c}={fmt(r.get(c, ''))}" for c in COLUMNS))
    return 0
