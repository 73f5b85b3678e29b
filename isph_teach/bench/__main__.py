"""``python -m isph_teach.bench SUITE [options]`` — see :mod:`isph_teach.bench`."""
import argparse
import os
import sys

SUITES = ("stability", "cost", "ppe", "tradeoff", "peer", "impact", "matrix-free")


def build_parser():
    p = argparse.ArgumentParser(prog="isph-teach bench",
                                description="benchmarks and scans; results under runs/bench/ "
                                "(--out data/bench refreshes the committed ones)")
    p.add_argument("suite", choices=SUITES)
    p.add_argument("--out", default=os.path.join("runs", "bench"),
                   help="output directory (default runs/bench; the committed results in "
                   "data/bench are refreshed only with an explicit --out data/bench)")
    p.add_argument("--workers", type=int, default=1,
                   help="worker processes (one single-threaded run each)")
    p.add_argument("--cases", nargs="+", help="subset of cases")
    p.add_argument("--schemes", nargs="+", default=["isph", "delta-isph", "brookshaw-isph"])
    p.add_argument("--full", action="store_true", help="the long version (resolution 128)")
    p.add_argument("--quick", action="store_true", help="a tiny version (checks the plumbing)")
    p.add_argument("--only", nargs="+", help="stability: only these scanned parameters")
    p.add_argument("--one-option-off", action="store_true",
                   help="impact: the three options with one switched off, at H/dx 40 and 80")
    p.add_argument("--realisations", action="store_true",
                   help="impact: the two main configurations at H/dx 40 and 80 under tighter "
                   "PPE tolerances and other CFL numbers, to T = 4.2 (how much a reading "
                   "depends on the run)")
    p.add_argument("--setup-peer", action="store_true",
                   help="peer: make the PySPH 1.0b2 environment (.peer-venv) if missing")
    p.add_argument("--peer-venv", help="peer: the PySPH environment (default <repo>/.peer-venv)")
    p.add_argument("--repeats", type=int, default=2,
                   help="peer: timed runs of each code and setting (the fastest is kept)")
    p.add_argument("--rtols", nargs="+", type=float,
                   help="peer: our PPE tolerances (default 1e-8 1e-4 1e-2)")
    p.add_argument("--cfls", nargs="+", type=float,
                   help="peer: larger CFL numbers tried at the loosest tolerance (default 0.6 1)")
    return p


def main(argv=None):
    argv = list(sys.argv[1:] if argv is None else argv)
    args = build_parser().parse_args(argv)
    args.argv = argv
    if args.workers < 1:
        print(f"isph-teach bench: error: --workers must be >= 1, got {args.workers}",
              file=sys.stderr)
        return 2
    if args.suite == "stability":
        from . import stability
        if args.cases:
            bad = [c for c in args.cases if c not in stability.CASES]
            if bad:
                print(f"isph-teach bench: error: unknown case(s) {bad}; choose from "
                      f"{', '.join(stability.CASES)}", file=sys.stderr)
                return 2
        return stability.main(args)
    if args.suite == "tradeoff":
        from . import tradeoff
        return tradeoff.main(args)
    if args.suite == "peer":
        from . import peer
        return peer.main(args)
    if args.suite == "impact":
        from . import impact
        return impact.main(args)
    if args.suite == "matrix-free":
        from . import matrix_free
        return matrix_free.main(args)
    if args.suite == "ppe":
        from . import ppe
        return ppe.main(args)
    from . import cost
    return cost.main(args)


if __name__ == "__main__":
    sys.exit(main())
