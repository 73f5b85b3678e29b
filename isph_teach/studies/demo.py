"""Side-by-side demo: the hydrostatic tank under ISPH and delta-ISPH, on the paper's square lattice.

``python -m isph_teach.studies.demo [--out DIR]`` runs both to t = 3 s (under a minute), writes the pressure
pictures and the iteration plot as PNG files, and prints the key numbers and the paths.
"""
import argparse
import os

import matplotlib.pyplot as plt

from .. import plotting
from ..simulation.loop import run


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default="demo-output")
    ap.add_argument("--resolution", type=float, default=24)
    ap.add_argument("--t-end", type=float, default=3.0)
    args = ap.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    results = [run("hydrostatic", s, resolution=args.resolution, t_end=args.t_end,
                   params={"packing": "square"}, progress=True) for s in ("isph", "delta-isph")]
    summaries = [r.summary() for r in results]
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2))
    for r, s, ax in zip(results, summaries, axes):
        dev = r.scene.pressure_deviation(r.state)
        plotting.particles(r, ax=ax, values=dev, vmin=-0.1, vmax=0.1, cmap="RdBu_r",
                           label="(p - rho g (H - y)) / rho g H",
                           title=f"{r.scheme.describe()}\nnoise {s['pressure_noise']:.3f} "
                                 f"rho g H, {s['ppe_iterations_mean']:.0f} it/step")
    fig.tight_layout()
    p1 = os.path.join(args.out, "hydrostatic_pressure.png")
    fig.savefig(p1, dpi=120)
    fig, ax = plt.subplots(figsize=(7, 3))
    plotting.iterations(results, ax=ax)
    fig.tight_layout()
    p2 = os.path.join(args.out, "hydrostatic_iterations.png")
    fig.savefig(p2, dpi=120)
    for r, s in zip(results, summaries):
        print(f"{r.scheme.describe():<32} pressure_noise {s['pressure_noise']:.4f}  "
              f"hydrostatic_error {s['hydrostatic_error']:.4f}  "
              f"PPE iterations/step {s['ppe_iterations_mean']:.1f}")
    print(f"figures written: {os.path.abspath(p1)}\n                 {os.path.abspath(p2)}")


if __name__ == "__main__":
    main()
