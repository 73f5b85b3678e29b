"""Peer suite: our delta-isph dam break against PySPH 1.0b2 on the same case, fairly.

PySPH runs in its own virtual environment, ``<repo>/.peer-venv`` (made on request with
``--setup-peer``: ``pip install --pre pysph==1.0b2`` and its build needs); its compile
cache (``~/.pysph``, ``~/.compyle``) is kept there too, by giving the PySPH processes
``HOME=<venv>/home``. PySPH's case: ``pysph run dam_break_2d --scheme sisph`` (column
34 x 67 particles at dx = 0.03 m, i.e. 1.02 m wide, tank 4 m); ours: ``dambreak
--resolution 33 --set column_width=1 --set tank_length=4`` (dx = 1/33 m), both to t = 0.7 s.

The protocol (each point measured, none assumed):

* **Loop time is the headline** (PySPH's "Run took", ours ``Result.wall_seconds``), wall
  time of the whole command beside it: PySPH's includes interpreter start, output and its
  example's post-processing, ours is in-process.
* PySPH's step is swept (``--timestep`` 1, 2, 2.5, 3 ms; its example uses 1 ms), serial
  and with OpenMP on all cores, with ``OMP_WAIT_POLICY=PASSIVE`` (spinning OpenMP threads
  make it 10-20x slower on a busy machine); a run that fails is a row with its status.
  PySPH's WCSPH at its own step is a row too (what many users would pick instead).
* Ours: PPE tolerances at CFL 0.3, larger CFLs at the loosest tolerance, and PySPH's own
  1 ms step; on all numba threads, and the rows the ratios use also on 1 thread.
* Fronts: leading fluid edge (largest particle x among the fluid within 0.5 a of the
  floor, + dx/2) from the wall behind the column, **normalised by each code's true column
  width a** (PySPH's particle span + one spacing), Z = x / a, T = t sqrt(2 g / a); compared
  with Martin & Moyce 2.25 in and Koshizuka & Oka's MPS front (largest |dZ|, T <= 2.8).
  **Equal accuracy** means a distance from the MPS front (the same idealised problem as
  both codes solve; Martin & Moyce's measured front lags it by up to 20 %) no larger than
  PySPH's plus one PySPH particle spacing (dx / a in Z): differences below one spacing are
  not resolved. Whether the row is as close to Martin & Moyce too is stated beside.
* **No report from busy cores**: before each timed run the suite waits up to ``WAIT`` s
  for the cores to be idle (other processes below ``BUSY_LIMIT`` of the CPU); if they do
  not become idle it stops with a message and writes nothing.
* PySPH's ``--dx`` option keeps the h and m of dx = 0.03 (a bug of the example), so no
  resolution scaling of PySPH is made here.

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
WAIT = 300.0       # seconds to wait for idle cores before each timed run
BUSY_LIMIT = 0.1   # fraction of all cores other processes may use while we time
PARAMS = {"column_width": A, "tank_length": 4.0}
PYSPH_CASE = "dam_break_2d"
PYSPH_STEPS = (0.001, 0.002, 0.0025, 0.003)   # SISPH's --timestep sweep (its own: 1 ms)
OUTPUT_EVERY = 0.02   # seconds of simulated time between PySPH output files (the front)
OUR_DT = 0.001        # PySPH's own step, for our fixed-step rows
COLUMNS = ("code", "scheme", "tolerance", "cfl", "dt", "threads", "status", "particles",
           "dx", "column_width", "steps", "loop_seconds", "wall_seconds",
           "loop_seconds_per_simulated_second", "seconds_per_simulated_second",
           "ppe_iterations_mean", "ppe_residual_mean", "ppe_residual_max",
           "front_vs_martin_moyce_relative_max", "front_vs_martin_moyce_max_abs_dZ",
           "front_vs_mps_max_abs_dZ", "busy_before")


class PeerUnavailable(RuntimeError):
    """PySPH could not be installed or run; the message says what failed and what to try."""


class CoresBusy(RuntimeError):
    """Other processes kept the cores busy: no timing would be fair."""


# ---- the peer environment -------------------------------------------------------------
def venv_python(venv):
    return os.path.join(venv, "bin", "python")


def pysph_env(venv, threads=None):
    """Environment for PySPH processes: compile cache under ``<venv>/home``; OpenMP threads
    that sleep when idle (``OMP_WAIT_POLICY=PASSIVE``)."""
    env = dict(os.environ, HOME=os.path.join(venv, "home"))
    env["OMP_NUM_THREADS"] = str(threads or os.cpu_count() or 1)
    env["OMP_WAIT_POLICY"] = "PASSIVE"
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


def pysph_command(python, out_dir, tf, scheme="sisph", dt=None, openmp=True):
    """The ``pysph run`` command line of one of our PySPH rows."""
    cmd = [os.path.join(os.path.dirname(python), "pysph"), "run", PYSPH_CASE,
           "--scheme", scheme, "--tf", str(tf), "-d", out_dir]
    if openmp:
        cmd.append("--openmp")
    if dt is not None:
        cmd += ["--timestep", str(dt), "--pfreq", str(max(1, round(OUTPUT_EVERY / dt)))]
    else:
        cmd += ["--pfreq", "200"]       # WCSPH's own step is ~1e-4 s
    return cmd


def run_pysph(python, venv, out_dir, tf, scheme="sisph", dt=None, openmp=True):
    """Run PySPH's dam break to ``tf``; (wall seconds of the process, exit code, the last
    lines of its output). A failed run is not an exception: the sweep records it."""
    cmd = pysph_command(python, out_dir, tf, scheme, dt, openmp)
    shutil.rmtree(out_dir, ignore_errors=True)      # no files of an earlier run
    t0 = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True, env=pysph_env(venv))
    wall = time.perf_counter() - t0
    with open(os.path.join(out_dir + ".log"), "w") as fh:
        fh.write(" ".join(cmd) + "\n" + p.stdout + p.stderr)
    tail = "\n".join((p.stdout + p.stderr).strip().splitlines()[-15:])
    return wall, p.returncode, tail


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
    if "solid_x" in out:
        out["outside"] = int(np.sum((x < out["solid_x"][0]) | (x > out["solid_x"][1])
                                    | (y < out["y0"] - 0.5 * out["dx"]) | ~np.isfinite(x)))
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
    """(max |relative| and max |dZ| vs Martin & Moyce 2.25 in, max |dZ| vs K&O MPS),
    T <= t_max."""
    from ..scenes.reference import front_comparison
    mm = front_comparison(np.asarray(T), np.asarray(Z), "martin-moyce-2.25in", t_max=t_max)
    mps = front_comparison(np.asarray(T), np.asarray(Z), "koshizuka-oka-mps", t_max=t_max)
    big = lambda v: float(np.max(np.abs(v))) if len(v) else math.nan  # noqa: E731
    return big(mm["relative"]), big(mm["difference"]), big(mps["difference"])


def settings(rtols, cfls, default_cfl=0.3):
    """Our (rtol, cfl) points: every tolerance at the default CFL, then the larger CFLs at
    the loosest tolerance (the time step is ours to choose, as PySPH chose its 1 ms)."""
    pts = [(r, default_cfl) for r in rtols]
    pts += [(max(rtols), c) for c in cfls if c != default_cfl]
    return pts


def as_accurate(row, peer):
    """Whether ``row``'s front is as accurate as ``peer``'s: its largest |dZ| from the MPS
    front no larger than the peer's plus one of the peer's particle spacings (dx / a in Z).

    The MPS front (Koshizuka & Oka 1996) solves the same idealised problem as both codes
    (an instantly removed gate, no wall friction); Martin & Moyce's measured front lags it
    by up to 20 % early on (the gate, the experiment), so a smaller distance from it is not
    a smaller error. That distance is reported beside (:func:`as_close_to_experiment`)."""
    return _within(row, peer, "front_vs_mps_max_abs_dZ")


def as_close_to_experiment(row, peer):
    """The same test against Martin & Moyce's measured front."""
    return _within(row, peer, "front_vs_martin_moyce_max_abs_dZ")


def _within(row, peer, key):
    slack = peer["dx"] / peer["column_width"]
    return math.isfinite(row[key]) and row[key] <= peer[key] + slack


def choose(ours, peer, dt=None):
    """Fastest (by loop time) of our completed rows as accurate as the peer
    (:func:`as_accurate`), among those with the fixed step ``dt`` if given; or None."""
    ok = [r for r in ours if r.get("status", "completed") == "completed"
          and (dt is None or r.get("dt") == dt) and as_accurate(r, peer)]
    return min(ok, key=lambda r: r["loop_seconds"]) if ok else None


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


def wait_for_quiet(max_wait, threshold=BUSY_LIMIT, probe=2.0):
    """Wait up to ``max_wait`` s for the other processes to leave the cores idle (busy <
    ``threshold`` over ``probe`` s); return the busy fraction last seen (recorded with each
    timing), or raise :class:`CoresBusy` if they stay busy."""
    t0 = time.monotonic()
    busy = cpu_busy(probe)
    while busy > threshold and time.monotonic() - t0 < max_wait:
        busy = cpu_busy(probe)
    if busy > threshold:
        raise CoresBusy(f"the cores stayed {100 * busy:.0f} % busy with other work for "
                        f"{max_wait:g} s (limit {100 * threshold:.0f} %): no fair timing is "
                        f"possible; nothing was written. Rerun when the machine is idle")
    return busy


# ---- our runs ---------------------------------------------------------------------------
def run_ours(rtol, threads, t_end=T_END, repeats=1, cfl=0.3, dt=None):
    """Our row at PPE tolerance ``rtol`` and CFL ``cfl`` (or the fixed step ``dt``): the
    fastest of ``repeats`` runs by loop time (the runs themselves are deterministic)."""
    rows = [_run_ours(rtol, threads, t_end, cfl, dt) for _ in range(repeats)]
    for r in rows:
        print(f"ours rtol {rtol:g}, {'dt %g' % dt if dt else 'cfl %g' % cfl}, {threads} "
              f"threads: loop {r['loop_seconds']:.2f} s (wall {r['wall_seconds']:.2f} s), "
              f"cores busy before {100 * r['busy_before']:.0f} %", flush=True)
    return min(rows, key=lambda r: r["loop_seconds"])


def _run_ours(rtol, threads, t_end, cfl=0.3, dt=None):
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
            timestep=TimeStepRule(cfl=cfl, dt=dt))
    wall = time.perf_counter() - t0
    h = r.history_arrays()
    T, Z = np.asarray(r.series["T"]), np.asarray(r.series["Z"])
    mm, mm_dz, mps = front_errors(T, Z)
    return dict(code="isph_teach", scheme="delta-isph", tolerance=rtol,
                cfl="" if dt else cfl, dt=dt or "", threads=threads,
                status="completed" if r.failure is None else f"failed: {r.failure}",
                particles=int(r.state.n_fluid), dx=A / RESOLUTION, column_width=A,
                steps=len(r.history), wall_seconds=wall, loop_seconds=r.wall_seconds,
                seconds_per_simulated_second=wall / r.state.t,
                loop_seconds_per_simulated_second=r.wall_seconds / r.state.t,
                ppe_iterations_mean=float(np.mean(h["ppe_iterations"])),
                ppe_residual_mean=float(np.mean(h["ppe_residual"])),
                ppe_residual_max=float(np.max(h["ppe_residual"])),
                front_vs_martin_moyce_relative_max=mm, front_vs_martin_moyce_max_abs_dZ=mm_dz,
                front_vs_mps_max_abs_dZ=mps, busy_before=busy, T=T, Z=Z,
                unconverged=int(np.sum(~h["ppe_converged"].astype(bool))))


# ---- PySPH's runs -----------------------------------------------------------------------
def warm_peer(python, venv, work, scheme, openmp):
    """One short run, which compiles PySPH's kernels for this scheme and threading."""
    wall, rc, tail = run_pysph(python, venv, os.path.join(work, "warm"), 0.01, scheme,
                               0.001 if scheme == "sisph" else None, openmp)
    if rc != 0:
        raise PeerUnavailable(f"PySPH's warm-up run failed (exit {rc}):\n{tail}")


def run_peer(python, venv, work, t_end=T_END, repeats=1, scheme="sisph", dt=0.001,
             openmp=True):
    """One PySPH row: the fastest of ``repeats`` timed runs by loop time (a failed run
    stops the repeats and gives the row its status)."""
    threads = (os.cpu_count() or 1) if openmp else 1
    label = f"{scheme}, {'dt %g' % dt if dt else 'its own dt'}, {threads} thread(s)"
    out = os.path.join(work, f"{scheme}-{dt or 'own'}-{threads}")
    best, status = None, "completed"
    for _ in range(repeats):
        busy = wait_for_quiet(WAIT)
        wall, rc, tail = run_pysph(python, venv, out, t_end, scheme, dt, openmp)
        if rc != 0:
            status = "failed: " + (tail.splitlines()[-1] if tail else f"exit {rc}")
            print(f"pysph {label}: {status}", flush=True)
            best = (wall, math.nan, busy)
            break
        with open(os.path.join(out, PYSPH_CASE + ".info")) as fh:
            loop = float(json.load(fh)["cpu_time"])     # PySPH's "Run took" (solver loop)
        print(f"pysph {label}: loop {loop:.1f} s (wall {wall:.1f} s), cores busy before "
              f"{100 * busy:.0f} %", flush=True)
        if best is None or loop < best[1]:
            best = (wall, loop, busy)
    wall, loop, busy = best
    row = dict(code="pysph-1.0b2", scheme=scheme,
               tolerance="~2 Jacobi sweeps" if scheme == "sisph" else "explicit",
               cfl="", dt=dt or "its own", threads=threads, status=status, wall_seconds=wall,
               loop_seconds=loop, ppe_iterations_mean="", ppe_residual_mean="",
               ppe_residual_max="", busy_before=busy)
    try:
        d = pysph_front(python, venv, out)
    except PeerUnavailable:
        d = None
    if d is None or not d["t"]:
        row.update(particles="", dx=math.nan, column_width=math.nan, steps="",
                   seconds_per_simulated_second=math.nan,
                   loop_seconds_per_simulated_second=math.nan,
                   front_vs_martin_moyce_relative_max=math.nan,
                   front_vs_martin_moyce_max_abs_dZ=math.nan,
                   front_vs_mps_max_abs_dZ=math.nan, T=np.zeros(0), Z=np.zeros(0))
        return row, d
    a = d["width"] + d["dx"]            # the true column width: particle span + a spacing
    x_wall = d["x0"] - 0.5 * d["dx"]
    T, Z = front_series(d["t"], d["xmax"], x_wall, d["dx"], a=a)
    mm, mm_dz, mps = front_errors(T, Z)
    t_done = d["t"][-1]
    if status == "completed" and d.get("outside"):
        status = f"completed; {d['outside']} fluid particles outside the tank at the end"
    row.update(status=status, particles=d["n"], dx=d["dx"], column_width=a,
               steps=max(d["count"]), seconds_per_simulated_second=wall / t_done,
               loop_seconds_per_simulated_second=loop / t_done,
               front_vs_martin_moyce_relative_max=mm, front_vs_martin_moyce_max_abs_dZ=mm_dz,
               front_vs_mps_max_abs_dZ=mps, T=T, Z=Z)
    return row, d


# ---- outputs ----------------------------------------------------------------------------
def write_fronts(rows, path):
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(("code", "scheme", "tolerance", "cfl", "dt", "threads", "T", "Z"))
        for r in rows:
            T, Z = np.asarray(r["T"]), np.asarray(r["Z"])
            if not len(T):
                continue
            keep = np.r_[True, np.diff(np.floor(T / 0.05)) > 0]   # one per 0.05 of T
            for t, z in zip(T[keep], Z[keep]):
                w.writerow((r["code"], r.get("scheme", ""), r["tolerance"], r.get("cfl", ""),
                            r.get("dt", ""), r["threads"], f"{t:.4f}", f"{z:.4f}"))


def _label(r, sep=" "):
    """A row in words: code, scheme, our tolerance, its step, threads (FAILED if it did
    not complete); ``sep`` between the scheme and the step (a line break in the figure)."""
    step = f"dt {r['dt']}" if r.get("dt") not in ("", None) else f"cfl {r['cfl']}"
    tol = "" if r["code"] != "isph_teach" else f" tol {r['tolerance']:g}"
    ok = "" if str(r["status"]).startswith("completed") else " FAILED"
    return f"{r['code']} {r['scheme']}{tol}{sep}{step}, {r['threads']} thread(s){ok}"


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
        if len(r["T"]):
            ax.plot(r["T"], r["Z"], lw=0.8, label=_label(r))
    ax.set_xlim(0, 3.3)
    ax.set_ylim(0.9, 5)
    ax.set_xlabel("T = t sqrt(2g/a)")
    ax.set_ylabel("Z = x/a")
    ax.legend(fontsize=6)
    bx.bar(range(len(rows)), [r["loop_seconds_per_simulated_second"] for r in rows])
    bx.set_xticks(range(len(rows)), [_label(r, "\n") for r in rows], fontsize=5, rotation=90)
    bx.set_yscale("log")
    bx.set_ylabel("loop seconds per simulated second")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _ratio(peer, ours, key):
    return peer[key] / ours[key] if ours and peer and ours[key] > 0 else math.nan


def main(args):
    from .machine import describe
    from .results import fmt, header, write_csv
    venv = args.peer_venv or DEFAULT_VENV
    try:
        python = ensure_pysph_venv(venv, install=args.setup_peer)
    except PeerUnavailable as e:
        print(f"peer suite skipped: {e}", file=sys.stderr)
        return 0 if not args.setup_peer else 1
    machine = describe()     # before the runs: the code they ran
    t_end = 0.07 if args.quick else T_END
    rtols = args.rtols or ([1e-4] if args.quick else [1e-8, 1e-4, 1e-2])
    cfls = args.cfls or ([] if args.quick else [0.6, 1.0])
    steps = PYSPH_STEPS[:1] if args.quick else PYSPH_STEPS
    threads = machine["numba_threads"]
    load = os.getloadavg()[0]
    print(f"load average before the runs: {load:.2f}", flush=True)
    work = os.path.join(venv, "runs")
    try:
        peers = []
        for openmp in (True, False):
            warm_peer(python, venv, work, "sisph", openmp)
            for dt in steps:
                peers.append(run_peer(python, venv, work, t_end, args.repeats, "sisph", dt,
                                      openmp)[0])
        if not args.quick:
            for openmp in (True, False):
                warm_peer(python, venv, work, "wcsph", openmp)
                peers.append(run_peer(python, venv, work, t_end, args.repeats, "wcsph", None,
                                      openmp)[0])
        _run_ours(1e-4, threads, t_end=0.01)                  # warm: compiles, once
        ours = [run_ours(rtol, threads, t_end, args.repeats, cfl)
                for rtol, cfl in settings(rtols, cfls)]
        ours += [run_ours(rtol, threads, t_end, args.repeats, dt=OUR_DT)
                 for rtol in dict.fromkeys((min(rtols), max(rtols)))]
        # the reference: PySPH's own example, SISPH at 1 ms with OpenMP
        ref = next(p for p in peers if p["scheme"] == "sisph" and p["dt"] == 0.001
                   and p["threads"] == (os.cpu_count() or 1))
        best = choose(ours, ref)
        best_1ms = choose(ours, ref, dt=OUR_DT)
        if threads != 1:          # the rows the ratios use, on one thread too
            chosen = [b for b in (best, best_1ms) if b is not None]
            for b in [b for k, b in enumerate(chosen) if b not in chosen[:k]]:
                ours.append(run_ours(b["tolerance"], 1, t_end, args.repeats,
                                     b["cfl"] or 0.3, b["dt"] or None))
    except CoresBusy as e:
        print(f"peer suite: {e}", file=sys.stderr)
        return 1
    except PeerUnavailable as e:
        print(f"peer suite: {e}", file=sys.stderr)
        return 1
    rows = peers + ours
    slack = ref["dx"] / ref["column_width"]
    lines = header("peer suite", machine, args.argv,
                   f"load before {load:.2f}; each timing the fastest (by loop time) of "
                   f"{args.repeats}, after waiting for idle cores (busy_before: fraction "
                   f"of the cores busy just before; limit {100 * BUSY_LIMIT:.0f} %)") + [
        f"pysph: {PYSPH_CASE} --scheme sisph --timestep {' / '.join(map(str, steps))} and "
        f"--scheme wcsph at its own step, --openmp ({os.cpu_count()} threads) and serial, "
        f"OMP_WAIT_POLICY=PASSIVE, --tf {t_end}; column {ref['column_width']:.4g} m wide "
        f"(particle span + dx {ref['dx']:.4g} m), {ref['particles']} particles",
        f"ours: dambreak resolution {RESOLUTION} column_width 1 tank_length 4 t_end "
        f"{t_end}, delta-isph, {threads} numba thread(s) unless the row says 1",
        f"fronts normalised by each code's own column width; equal accuracy = max |dZ| "
        f"from the MPS front <= PySPH's + one PySPH spacing ({slack:.3f} in Z); PySPH's "
        f"max |dZ| from MPS {ref['front_vs_mps_max_abs_dZ']:.3f}, from Martin & Moyce "
        f"{ref['front_vs_martin_moyce_max_abs_dZ']:.3f}",
        f"reference: {_label(ref)}: loop {ref['loop_seconds']:.2f} s"]
    for name, b in (("at equal accuracy", best), ("at PySPH's own 1 ms step", best_1ms)):
        if b is None:
            lines.append(f"{name}: NO row of ours was as accurate as the reference")
            continue
        one = next((o for o in ours if o["threads"] == 1 and o["tolerance"] == b["tolerance"]
                    and o["cfl"] == b["cfl"] and o["dt"] == b["dt"]), None)
        lines.append(
            f"{name}: {_label(b)}: loop {b['loop_seconds']:.2f} s -> "
            f"{_ratio(ref, b, 'loop_seconds'):.2f}x PySPH by loop time "
            f"({_ratio(ref, b, 'wall_seconds'):.2f}x by wall time)"
            + (f"; on 1 thread loop {one['loop_seconds']:.2f} s -> "
               f"{_ratio(ref, one, 'loop_seconds'):.2f}x" if one else "")
            + f"; max |dZ| from MPS {b['front_vs_mps_max_abs_dZ']:.3f}, from Martin & Moyce "
              f"{b['front_vs_martin_moyce_max_abs_dZ']:.3f} ("
            + ("also" if as_close_to_experiment(b, ref) else "NOT")
            + " within one spacing of PySPH's)")
    os.makedirs(args.out, exist_ok=True)
    write_csv(os.path.join(args.out, "peer.csv"), COLUMNS, rows, lines)
    write_fronts(rows, os.path.join(args.out, "peer_front.csv"))
    plot(rows, os.path.join(args.out, "peer.png"))
    for line in lines[3:]:
        print(line)
    for r in rows:
        print("  " + ", ".join(f"{c}={fmt(r.get(c, ''))}" for c in COLUMNS))
    return 0
