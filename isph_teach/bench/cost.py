"""Cost suite: microseconds per particle-step by phase, and how cost grows with N.

Each point is one run after a warm-up run (numba compiles, or loads its cache, once per
process; the first step of every run is excluded from the timings and reported as
``compile_seconds``). Phases come from :func:`isph_teach.schemes.advance`: neighbour
search, operators (all SPH sums, matrix assembly, velocity update, shifting) and the
pressure solve; "rest" is the remainder of the wall time (diagnostics, probes, Python).
The growth exponent k fits seconds per step = c N^k over the resolutions of a case (at the
default PPE tolerance). Extra rows: delta-isph dambreak at the largest resolution at
looser tolerances (``LOOSER_RTOLS``), to show what the tolerance costs.
"""
import math
import os

import numpy as np

CASES = {
    "hydrostatic": dict(scene="hydrostatic", t_end=0.3),
    "dambreak": dict(scene="dambreak", t_end=0.03),
}
RESOLUTIONS = [16, 32, 64]
FULL_RESOLUTIONS = [16, 32, 64, 128]
COLUMNS = ("case", "scheme", "resolution", "rtol", "n_fluid", "n_wall", "steps", "threads",
           "us_per_fluid_particle_step", "us_per_total_particle_step", "us_neighbours",
           "us_operators", "us_ppe_solve", "us_rest",
           "ppe_iterations_mean", "ppe_method", "ppe_preconditioner", "compile_seconds",
           "wall_seconds")
LOOSER_RTOLS = (1e-6, 1e-4)   # extra delta-isph dambreak points at the largest resolution


def measure(case, scheme, resolution, threads, rtol=None):
    """One timed run (after a short warm-up run in the same process); ``rtol`` None: the
    default PPE tolerance."""
    import numba
    from ..solvers.linear import SolverSettings
    from ..simulation.loop import run
    numba.set_num_threads(threads)
    c = CASES[case]
    solver = SolverSettings() if rtol is None else SolverSettings(rtol=rtol)
    run(c["scene"], scheme, resolution=8, t_end=c["t_end"] / 10, solver=solver)   # warm-up
    r = run(c["scene"], scheme, resolution=resolution, t_end=c["t_end"], solver=solver)
    s = r.summary()
    steps, n = s["steps"] - 1, s["n_fluid"]     # the first step is excluded from timings
    scale = 1e6 / max(steps, 1) / max(n, 1)
    phases = {k: s.get(f"seconds_{k}", 0.0) * scale for k in ("neighbours", "operators",
                                                              "ppe_solve")}
    total = s["wall_seconds"] * scale
    return dict(case=case, scheme=scheme, resolution=resolution, rtol=solver.rtol, n_fluid=n,
                n_wall=s["n_wall"], steps=steps, threads=threads,
                us_per_fluid_particle_step=total,
                us_per_total_particle_step=total * n / max(n + s["n_wall"], 1),
                us_neighbours=phases["neighbours"], us_operators=phases["operators"],
                us_ppe_solve=phases["ppe_solve"], us_rest=total - sum(phases.values()),
                ppe_iterations_mean=s["ppe_iterations_mean"], ppe_method=s["ppe_method"],
                ppe_preconditioner=s.get("ppe_preconditioner"),
                compile_seconds=s["compile_seconds"], wall_seconds=s["wall_seconds"])


def growth_exponents(rows):
    """k in seconds-per-step ~ N^k, per (case, scheme, threads)."""
    out = {}
    for key in dict.fromkeys((r["case"], r["scheme"], r["threads"]) for r in rows):
        pts = [r for r in rows if (r["case"], r["scheme"], r["threads"]) == key]
        if len(pts) < 2:
            continue
        n = np.log([p["n_fluid"] for p in pts])
        t = np.log([p["us_per_fluid_particle_step"] * p["n_fluid"] for p in pts])
        out[key] = float(np.polyfit(n, t, 1)[0])
    return out


def thread_scaling(rows):
    """Time with 1 thread / time with the most threads, per (case, scheme, resolution,
    rtol) measured at both."""
    out = {}
    for key in dict.fromkeys((r["case"], r["scheme"], r["resolution"], r["rtol"]) for r in rows):
        pts = {r["threads"]: r["us_per_fluid_particle_step"] for r in rows
               if (r["case"], r["scheme"], r["resolution"], r["rtol"]) == key}
        if 1 in pts and max(pts) > 1:
            out[key] = (max(pts), pts[1] / pts[max(pts)])
    return out


def plot(rows, path):
    import matplotlib.pyplot as plt
    cases = list(dict.fromkeys(r["case"] for r in rows))
    fig, axes = plt.subplots(1, 2 * len(cases), figsize=(5.5 * len(cases) * 2 / 2, 3.6),
                             squeeze=False)
    for i, case in enumerate(cases):
        ax, bx = axes[0][2 * i], axes[0][2 * i + 1]
        for scheme in dict.fromkeys(r["scheme"] for r in rows):
            pts = [r for r in rows if r["case"] == case and r["scheme"] == scheme]
            if not pts:
                continue
            for threads in sorted({p["threads"] for p in pts}):
                q = [p for p in pts if p["threads"] == threads]
                ax.plot([p["n_fluid"] for p in q], [p["us_per_fluid_particle_step"] for p in q],
                        "o-", label=f"{scheme}, {threads} thr")
        ax.set_xscale("log")
        ax.set_xlabel("fluid particles N")
        ax.set_ylabel("µs per fluid particle-step")
        ax.set_title(f"{case}: total")
        ax.legend(fontsize=7)
        big = max(r["resolution"] for r in rows if r["case"] == case)
        q = [r for r in rows if r["case"] == case and r["resolution"] == big]
        labels = [f"{r['scheme']}\n{r['threads']} thr" for r in q]
        bottom = np.zeros(len(q))
        for part in ("neighbours", "operators", "ppe_solve", "rest"):
            v = np.array([r[f"us_{part}"] for r in q])
            bx.bar(range(len(q)), v, bottom=bottom, label=part)
            bottom += v
        bx.set_xticks(range(len(q)))
        bx.set_xticklabels(labels, fontsize=7)
        bx.set_title(f"{case}, resolution {big}: split")
        bx.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(args):
    from .machine import describe
    from ..solvers.linear import SolverSettings
    from .results import header, write_csv, write_machine
    os.makedirs(args.out, exist_ok=True)
    machine = describe()     # before the runs: the code they ran
    load = os.getloadavg()[0]
    cases = args.cases or list(CASES)
    resolutions = FULL_RESOLUTIONS if args.full else RESOLUTIONS
    if args.quick:
        resolutions = [8, 12]
    rows = []
    import numba
    thread_counts = sorted({1, numba.config.NUMBA_NUM_THREADS})
    for case in cases:
        for scheme in args.schemes:
            for res in resolutions:
                if scheme == "isph" and res > 32 and not args.full:
                    # unstabilised D-G+ needs hundreds of iterations a step there: one run
                    # took over 10 min (measured); --full includes it
                    continue
                for threads in thread_counts:
                    row = measure(case, scheme, res, threads)
                    rows.append(row)
                    print(f"{case} {scheme} res {res} threads {threads}: "
                          f"{row['us_per_fluid_particle_step']:.2f} µs/particle-step "
                          f"(solve {row['us_ppe_solve']:.2f}, operators "
                          f"{row['us_operators']:.2f}, neighbours {row['us_neighbours']:.2f})",
                          flush=True)
    if "dambreak" in cases and "delta-isph" in args.schemes and not args.quick:
        for rtol in LOOSER_RTOLS:        # the tolerance trade at the largest resolution
            for threads in thread_counts:
                row = measure("dambreak", "delta-isph", max(resolutions), threads, rtol)
                rows.append(row)
                print(f"dambreak delta-isph res {max(resolutions)} rtol {rtol:g} threads "
                      f"{threads}: {row['us_per_fluid_particle_step']:.2f} µs/particle-step",
                      flush=True)
    k = growth_exponents([r for r in rows if r["rtol"] == SolverSettings().rtol])
    lines = header("cost suite", machine, args.argv,
                   f"numba {machine['numba']}, threading layer {machine['threading_layer']}; "
                   f"the first step of each run (compilation) excluded; µs per fluid "
                   f"particle-step = wall seconds / steps / fluid particles (per total: / all "
                   f"particles, walls included); load average before {load:.2f}")
    lines += [f"growth: {case} {scheme} {threads} thread(s): time per step ~ N^{v:.3f}"
              for (case, scheme, threads), v in k.items()]
    lines += [f"threads: {case} {scheme} resolution {res} rtol {rtol:g}: speed-up with {m} "
              f"threads {speed:.2f} (time on 1 thread / time on {m})"
              for (case, scheme, res, rtol), (m, speed) in thread_scaling(rows).items()]
    path = write_csv(os.path.join(args.out, "cost.csv"), COLUMNS, rows, lines)
    plot(rows, os.path.join(args.out, "cost.png"))
    write_machine(args.out, machine)
    print(f"wrote {path} and cost.png")
    return 0
