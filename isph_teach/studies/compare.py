"""Running one scene under several schemes and comparing them (``isph-teach compare``).

``compare(scene, schemes, resolution, t_end, out)`` runs each scheme (or reloads a previous
run with ``reuse=True``, which rewrites the run's directory from its pickle), writes each run's directory ``out/<scheme>/`` (summary.json,
probes.csv, history.csv, snapshots, figures, and ``result.pkl``, the whole Result, so that
figures can be redrawn without rerunning) and then the side-by-side figures and CSV tables
of :mod:`isph_teach.scenes.spheric2.figures` in ``out/``.

Runs use ``record_history=False`` in the pressure solver (the per-iteration residual is not
kept; iteration counts are unchanged, each CG/BiCGSTAB iteration saves one product).
"""
import os
import pickle
import warnings

from ..schemes import SCHEMES, make_scheme
from ..simulation.errors import SimulationError
from ..simulation.loop import run
from ..simulation.output import write_run
from ..solvers.linear import SolverSettings
from ..scenes.spheric2.figures import write_comparison

COMPARABLE = ("spheric2",)
DEFAULT_FIELD_TIMES = (0.5, 0.9, 2.0, 4.0)


def parse_schemes(text):
    """'isph,delta-isph' -> ['isph', 'delta-isph'] (checked)."""
    names = [s.strip() for s in str(text).split(",") if s.strip()]
    if not names:
        raise ValueError("give at least one scheme, e.g. --schemes isph,delta-isph")
    bad = [s for s in names if s not in SCHEMES]
    if bad:
        raise ValueError(f"unknown scheme(s) {', '.join(bad)}; choose from {', '.join(SCHEMES)}")
    if len(set(names)) != len(names):
        raise ValueError(f"scheme listed twice in {text!r}")
    return names


def run_one(scene, scheme, resolution, t_end, out, rtol=1e-8, preconditioner="jacobi",
            method="auto", progress=False, params=None, **scheme_options):
    """Run one scheme into ``out/<scheme>`` and pickle the Result there (result.pkl).

    ``params``: scene parameters (as in ``run()``); ``scheme_options``: the scheme's
    options (e.g. ``**PAPER_ONLY`` for the paper's scheme whatever the scene recommends)."""
    solver = SolverSettings(method=method, preconditioner=preconditioner, rtol=rtol,
                            record_history=False)
    run_dir = os.path.join(out, scheme)
    # pickle first, then write (a failing figure must not lose an hour of computing)
    try:
        result = run(scene, make_scheme(scheme, solver=solver, **scheme_options),
                     resolution=resolution, t_end=t_end, progress=progress, params=params)
    except SimulationError as exc:
        # keep the failed run up to its failure (summary status "failed"), compare the rest
        result = exc.result
        warnings.warn(f"{scheme} failed: {exc}; its results stop at t = "
                      f"{result.state.t:.4g} s", RuntimeWarning, stacklevel=2)
    os.makedirs(run_dir, exist_ok=True)
    with open(os.path.join(run_dir, "result.pkl"), "wb") as fh:
        pickle.dump(result, fh)
    write_run(result, run_dir)
    return result


def load_result(out, scheme):
    path = os.path.join(out, scheme, "result.pkl")
    if not os.path.isfile(path):
        raise FileNotFoundError(f"no saved run {path}; run without --reuse first")
    with open(path, "rb") as fh:
        return pickle.load(fh)


def compare(scene, schemes, resolution, t_end, out, field_times=DEFAULT_FIELD_TIMES,
            reuse=False, rtol=1e-8, preconditioner="jacobi", method="auto", progress=False):
    """Run (or reload) each scheme, then write the comparison figures and tables in ``out``.

    Returns (results, list of written files).
    """
    if scene not in COMPARABLE:
        raise ValueError(f"compare knows the scene(s) {', '.join(COMPARABLE)}, got {scene!r}")
    schemes = parse_schemes(",".join(schemes) if not isinstance(schemes, str) else schemes)
    os.makedirs(out, exist_ok=True)
    results = []
    for name in schemes:
        if reuse:
            r = load_result(out, name)
            if abs(r.scene.resolution - resolution) > 1e-9:
                raise ValueError(f"saved {name} run has resolution {r.scene.resolution:g}, "
                                 f"not {resolution:g}")
            write_run(r, os.path.join(out, name))   # summary/figures with the current code
        else:
            r = run_one(scene, name, resolution, t_end, out, rtol=rtol,
                        preconditioner=preconditioner, method=method, progress=progress)
        results.append(r)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        files = write_comparison(results, out, field_times)
    return results, files
