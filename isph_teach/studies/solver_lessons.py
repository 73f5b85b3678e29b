r"""Numerics for the lesson on pressure-solver iterations (notebooks/05_ppe_iterations).

The lesson compares, on the *same* particle configurations, the three pressure systems of
:mod:`isph_teach.studies.pressure_iterations` (``dg``: D-G+ of isph, eq. 3; ``dg+delta``:
with the implicit delta term, delta = 0.02, eqs. 11-12; ``brookshaw``: Brookshaw's
Laplacian with p = 0 on detected free-surface particles), solved with the package's
Krylov methods and preconditioners (:func:`isph_teach.solvers.linear.solve_linear`), and
explains the counts by the spectra of the preconditioned matrices.

* :func:`configurations` / :func:`dambreak_configurations`: one delta-isph run, snapshots
  at chosen times (for the dam break T = t sqrt(2 g / a)), and the three systems at each;
* :func:`solve` / :func:`iteration_table`: iteration counts (and residual histories) at a
  common relative tolerance, no fallback;
* :func:`fewer_percent`, :func:`ratio`, :func:`orderings`: the comparisons the lesson asserts;
* :func:`jacobi_spectrum`, :func:`ilu_spectrum`, :func:`slowest_mode`: eigenvalues of the
  preconditioned matrices on the rows that are solved (the fixed rows are identity rows
  decoupled from the rest: eigenvalue 1, nothing to learn);
* :func:`lattice_symbols`: the eigenvalue of each operator for the Fourier modes of a
  periodic lattice, where the checkerboard is an exact eigenvector;
* :func:`nearest_neighbour_roughness`: how much a field alternates from one particle to
  the next (2 for a checkerboard, about 0 for a smooth field).
"""
import math

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..pressure.matrices import OperatorMatrices
from ..scenes import make_scene
from ..schemes.step import predict_positions
from ..schemes.timestep import TimeStepRule
from ..simulation.loop import run, time_step
from ..solvers.jacobi import inverse_diagonal
from ..solvers.linear import SolverSettings, _preconditioner, solve_linear
from ..sph.neighbours import find_pairs
from . import pressure_iterations as pi

SYSTEM_NAMES = tuple(name for name, _ in pi.SYSTEMS)      # dg, dg+delta, brookshaw
PRECONDITIONERS = ("jacobi", "ilu", "two-level")
ILU_DROP_TOL, ILU_FILL_FACTOR = 1e-5, 20     # those of solvers.linear's ILU
COLOURS = {"dg": "tab:red", "dg+delta": "tab:blue", "brookshaw": "tab:green"}


def configurations(scene, resolution, times, time_unit=1.0, params=None, progress=False):
    """Configurations of one delta-isph run of ``scene`` at ``times`` (in units of
    ``time_unit`` seconds): (result, list of dicts with T (the snapshot's own time in those
    units), t [s], dt (the step rule's Δt for that state), state (the snapshot as a State)
    and systems {name: PressureSystem}, built by
    :func:`isph_teach.studies.pressure_iterations.systems_at`, i.e. by
    :func:`isph_teach.schemes.build_pressure_system` of each scheme from the same state)."""
    t_end = max(times) * time_unit
    result = run(scene, "delta-isph", resolution=resolution, t_end=t_end,
                 snapshot_every=t_end / 40.0, params=params or {}, progress=progress)
    rule = TimeStepRule()
    configs = []
    for T in times:
        snap = min(result.snapshots, key=lambda s: abs(float(s["t"]) / time_unit - T))
        state = pi.snapshot_state(snap, result.model)
        dt = time_step(state, result.model, rule)
        systems, _ = pi.systems_at(snap, result.model, dt)
        configs.append(dict(T=float(snap["t"]) / time_unit, t=float(snap["t"]), dt=dt,
                            state=state, systems=systems))
    return result, configs


def dambreak_configurations(resolution=16, times=(1.0, 1.25, 1.5, 1.75, 2.0),
                            progress=False):
    """:func:`configurations` of the dam break (default geometry, ``resolution`` particles
    per column width a) at the dimensionless times T = t sqrt(2 g / a)."""
    scene = make_scene("dambreak", resolution)
    unit = 1.0 / math.sqrt(2.0 * scene.g / scene.column_width)
    return configurations("dambreak", resolution, times, unit, progress=progress)


def methods_for(system):
    """The Krylov methods valid for a system: CG only when it is symmetric."""
    return ("cg", "bicgstab", "gmres") if system.symmetric else ("bicgstab", "gmres")


def solve(system, method, preconditioner, rtol=1e-8, maxiter=5000, history=True):
    """SolveInfo of one solve of ``system`` from a zero start, no fallback. ``maxiter`` counts
    iterations for every method (GMRES(50): maxiter / 50 restart cycles). CG is refused for
    a non-symmetric system (it would not solve it)."""
    if method == "cg" and not system.symmetric:
        raise ValueError("CG needs a symmetric system; with wall rows the system is not "
                         "symmetric: use bicgstab or gmres")
    cap = max(maxiter // 50, 1) if method == "gmres" else maxiter
    settings = SolverSettings(method=method, preconditioner=preconditioner, rtol=rtol,
                              maxiter=cap, record_history=history, fallback="none")
    with np.errstate(all="ignore"):       # a diverging BiCGSTAB may overflow
        _, info = solve_linear(system.A, system.b, settings=settings,
                               symmetric=system.symmetric, aggregates=system.aggregates)
    return info


def iteration_table(configs, methods=("bicgstab", "gmres"), preconditioners=PRECONDITIONERS,
                    rtol=1e-8, maxiter=5000, history=False):
    """One row (dict) per configuration x system x method x preconditioner."""
    rows = []
    for c in configs:
        for name, system in c["systems"].items():
            for method in methods:
                if method not in methods_for(system):
                    continue
                for pre in preconditioners:
                    info = solve(system, method, pre, rtol, maxiter, history)
                    rows.append(dict(T=c["T"], system=name, method=method,
                                     preconditioner=pre, iterations=info.iterations,
                                     converged=info.converged, residual=info.residual,
                                     history=info.history, n=int(system.A.shape[0]),
                                     nnz=int(system.A.nnz)))
    return rows


def _select(rows, method, preconditioner, system):
    return {r["T"]: r for r in rows if r["method"] == method
            and r["preconditioner"] == preconditioner and r["system"] == system}


def fewer_percent(rows, method, preconditioner, system, reference="brookshaw"):
    """100 (1 - mean iterations of ``system`` / mean of ``reference``) over the common
    configurations: the paper's "x % fewer iterations" (the definition of
    :func:`isph_teach.studies.pressure_iterations.summarise`); negative means more."""
    a = _select(rows, method, preconditioner, system)
    b = _select(rows, method, preconditioner, reference)
    common = sorted(set(a) & set(b))
    return 100.0 * (1.0 - np.mean([a[t]["iterations"] for t in common])
                    / np.mean([b[t]["iterations"] for t in common]))


def ratio(rows, method, preconditioner, system, reference="brookshaw"):
    """{T: iterations of ``system`` / iterations of ``reference``} per configuration."""
    a = _select(rows, method, preconditioner, system)
    b = _select(rows, method, preconditioner, reference)
    return {t: a[t]["iterations"] / max(b[t]["iterations"], 1) for t in sorted(set(a) & set(b))}


def orderings(rows, method, preconditioner):
    """{T: system names from fewest to most iterations ('<' strict, '=' a tie)}."""
    out = {}
    for t in sorted({r["T"] for r in rows}):
        q = sorted((r["iterations"], r["system"]) for r in rows if r["T"] == t
                   and r["method"] == method and r["preconditioner"] == preconditioner)
        text = q[0][1]
        for (i0, _), (i1, name) in zip(q, q[1:]):
            text += (" = " if i1 == i0 else " < ") + name
        out[t] = text
    return out


def all_converged(rows):
    return all(r["converged"] for r in rows)


# ---- spectra ---------------------------------------------------------------------------
def active_block(system):
    """(indices of the solved rows, CSC matrix of A on them). The fixed rows (p = 0) are
    identity rows whose columns are removed too, so they decouple exactly."""
    act = np.flatnonzero(~system.fixed)
    return act, sp.csr_matrix(system.A)[act][:, act].tocsc()


def jacobi_spectrum(system, vectors=False):
    """Eigenvalues (complex) of D^-1 A on the solved rows (D = diag A), with the
    eigenvectors as columns if ``vectors``."""
    _, A = active_block(system)
    J = inverse_diagonal(A.diagonal())[:, None] * A.toarray()
    return sla.eig(J, right=True) if vectors else sla.eigvals(J)


def ilu_spectrum(system):
    """Eigenvalues of M^-1 A on the solved rows, M the package's ILU preconditioner (the
    same factorisation as ``preconditioner='ilu'``)."""
    _, A = active_block(system)
    M = _preconditioner(A, "ilu")
    return sla.eigvals(M.matmat(A.toarray()))


def ilu_fill(system):
    """(non-zeros of the incomplete factors L + U, of the exact sparse LU factors, of A) on
    the solved rows, with the ILU parameters of ``preconditioner='ilu'`` (drop tolerance
    1e-5, fill factor 20, :mod:`isph_teach.solvers.linear`; tests/test_solver_lessons.py
    checks that this factorisation is the solver's)."""
    _, A = active_block(system)
    ilu = spla.spilu(A, drop_tol=ILU_DROP_TOL, fill_factor=ILU_FILL_FACTOR)
    lu = spla.splu(A)
    return ilu.L.nnz + ilu.U.nnz, lu.L.nnz + lu.U.nnz, A.nnz


def condition_estimate(eigenvalues):
    """max |lambda| / min |lambda|: a condition estimate of a preconditioned matrix (for a
    non-normal matrix only an indication: its eigenvectors are not orthogonal)."""
    a = np.abs(eigenvalues)
    return float(a.max() / a.min())


def slowest_mode(system, k=0):
    """The eigenvector of D^-1 A with the (k+1)-th smallest |eigenvalue|, as a real field
    over all particles (0 on fixed rows), normalised to max |v| = 1, and its eigenvalue."""
    act, _ = active_block(system)
    lam, vec = jacobi_spectrum(system, vectors=True)
    i = np.argsort(np.abs(lam))[k]
    v = vec[:, i]
    v = v * np.exp(-1j * np.angle(v[np.argmax(np.abs(v))]))    # rotate to a real vector
    full = np.zeros(system.A.shape[0])
    full[act] = v.real
    return full / np.max(np.abs(full)), complex(lam[i])


def nearest_neighbour_roughness(state, model, values, dt=0.0, radius=1.2):
    """sum (v_i - v_j)^2 / sum (v_i^2 + v_j^2) over pairs of fluid particles closer than
    ``radius`` dx (at r* = r + dt u, eq. 1, where the systems are assembled): 2 when every
    such neighbour has the opposite value (a checkerboard), about 0 for a smooth field."""
    s = state.copy()
    if dt:
        predict_positions(s, model, dt)
    f = s.is_fluid
    x, y, v = s.x[f], s.y[f], np.asarray(values)[f]
    pairs = find_pairs(x, y, model.h, model.kernel_code, model.periodic)
    i = np.repeat(np.arange(len(x)), np.diff(pairs.start))
    j = pairs.nbr
    close = np.hypot(pairs.rx, pairs.ry) < radius * model.dx
    i, j = i[close], j[close]
    return float(np.sum((v[i] - v[j]) ** 2) / np.sum(v[i] ** 2 + v[j] ** 2))


# ---- the periodic lattice --------------------------------------------------------------
def lattice_operators(resolution=16, delta=0.02):
    """On the periodic lattice of the taylor-green scene (``resolution`` particles per
    side, the package's kernel and h): {name: CSR matrix} of the three fluid operators
    -D-G+ (dg), -D-G+ - delta (L - D+G-) (dg+delta) and -L (brookshaw), and the state."""
    scene = make_scene("taylor-green", resolution)
    model, state = scene.build(0)
    pairs = find_pairs(state.x, state.y, model.h, model.kernel_code, model.periodic)
    ops = OperatorMatrices(pairs, state.vol)
    dg = -ops.d_minus_g_plus(state.is_fluid)
    term = -(ops.laplacian - ops.d_plus_g_minus())
    return {"dg": dg.tocsr(), "dg+delta": (dg + delta * term).tocsr(),
            "brookshaw": (-ops.laplacian).tocsr(), "delta term": term.tocsr()}, state, model


def lattice_symbols(resolution=16, delta=0.02, scaled=True):
    """The eigenvalue of each lattice operator for the Fourier modes p = cos(k (x + y))
    along the diagonal of the wavenumber plane, k dx / pi = 0 ... 1 (1: the checkerboard
    (-1)^(i+j)): p^T A p / p^T D p (D = diag A: the eigenvalue of D^-1 A, what Jacobi sees)
    if ``scaled``, else p^T A p / p^T p. On a periodic lattice these modes are exact
    eigenvectors of every operator here. Returns (k dx / pi, {name: values}), names dg,
    dg+delta, brookshaw and 'delta term' (L - D+G-, without the factor delta)."""
    mats, state, model = lattice_operators(resolution, delta)
    n = resolution
    L = n * model.dx
    ms = np.arange(0, n // 2 + 1)
    out = {name: [] for name in ("dg", "dg+delta", "brookshaw", "delta term")}
    for m in ms:
        k = 2.0 * math.pi * m / L
        p = np.cos(k * (state.x + state.y))
        for name in out:
            A = mats[name]
            w = A.diagonal() if scaled else np.ones(len(p))
            out[name].append(float(p @ (A @ p)) / float(p @ (w * p)))
    return 2.0 * ms / n, {k: np.array(v) for k, v in out.items()}


def lattice_spectrum(resolution=16, delta=0.02):
    """{name: sorted eigenvalues of D^-1/2 A D^-1/2} of the lattice operators (symmetric:
    real eigenvalues, those of D^-1 A)."""
    mats, _, _ = lattice_operators(resolution, delta)
    out = {}
    for name in ("dg", "dg+delta", "brookshaw"):
        A = mats[name].toarray()
        s = 1.0 / np.sqrt(np.diag(A))
        out[name] = np.sort(sla.eigvalsh(s[:, None] * A * s[None, :]))
    return out


# ---- pictures --------------------------------------------------------------------------
def plot_histories(rows, T, preconditioners=PRECONDITIONERS, methods=("bicgstab", "gmres"),
                   rtol=1e-8):
    """Residual histories at configuration T: one panel per preconditioner, a colour per
    system, solid BiCGSTAB (true residual) and dashed GMRES (its preconditioned residual)."""
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, len(preconditioners), figsize=(9.5, 3.4), sharey=True)
    styles = {"cg": ":", "bicgstab": "-", "gmres": "--"}
    for ax, pre in zip(np.atleast_1d(axes), preconditioners):
        for r in rows:
            if r["T"] != T or r["preconditioner"] != pre or r["method"] not in methods:
                continue
            h = np.asarray(r["history"], float)
            if len(h):
                ax.semilogy(np.arange(1, len(h) + 1), h, styles[r["method"]],
                            color=COLOURS[r["system"]], lw=1.2,
                            label=f"{r['system']} {r['method']} ({r['iterations']})")
        ax.axhline(rtol, color="0.5", lw=0.8)
        ax.set_title(pre, fontsize=10)
        ax.set_xlabel("iteration")
        if pre == "ilu":
            ax.set_xlim(0, 20)
        ax.legend(fontsize=6)
    np.atleast_1d(axes)[0].set_ylabel("relative residual")
    fig.tight_layout()
    return fig
