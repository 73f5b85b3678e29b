"""Final states of short runs of every scene under every scheme, to check that a change
that should not alter the numerics leaves them bit for bit the same.

    python tests/fingerprint_runs.py write DIR     # before the change
    python tests/fingerprint_runs.py check DIR     # after it: exit 1 on any difference

Each case stores the final x, y, ux, uy, p of one run (``np.array_equal``, not a
tolerance). Not a pytest module: it runs minutes, and its reference is the code before
the change, not a committed file.
"""
import os
import sys

import numpy as np

CASES = {
    "hydrostatic": (12, 0.2),
    "dambreak": (12, 0.1),
    "taylor-green": (20, 0.05),
    "elliptical-drop": (12, 0.002),
    "spheric2": (10, 0.3),
}
SCHEMES = ("isph", "delta-isph", "brookshaw-isph")
# variants on one scene each: the switches whose code paths a move could break
VARIANTS = {
    "dambreak-delta-renorm": ("dambreak", "delta-isph", dict(renormalise=True)),
    "dambreak-delta-shift": ("dambreak", "delta-isph", dict(shifting=True)),
    "hydrostatic-isph-ilu": ("hydrostatic", "isph", dict(solver=("bicgstab", "ilu"))),
    "hydrostatic-delta-jacobi": ("hydrostatic", "delta-isph", dict(solver=("numba", "jacobi"))),
    "taylor-green-brookshaw-noshift": ("taylor-green", "brookshaw-isph", dict(shifting=False)),
    "hydrostatic-delta-cubic": ("hydrostatic", "delta-isph", dict(kernel="cubic_spline")),
}


def _run(scene, scheme, options):
    from isph_teach import SolverSettings, make_scene, run
    options = dict(options)
    kernel = options.pop("kernel", None)
    if "solver" in options:
        method, prec = options.pop("solver")
        options["solver"] = SolverSettings(method=method, preconditioner=prec)
    res, t_end = CASES[scene]
    sc = make_scene(scene, res, **({"kernel": kernel} if kernel else {}))
    r = run(sc, scheme, t_end=t_end, **options)
    s = r.state
    return dict(x=s.x, y=s.y, ux=s.ux, uy=s.uy, p=s.p, steps=np.int64(len(r.history)))


def cases():
    for scene in CASES:
        for scheme in SCHEMES:
            yield f"{scene}-{scheme}", (scene, scheme, {})
    yield from VARIANTS.items()


def main(argv):
    if len(argv) != 2 or argv[0] not in ("write", "check"):
        print(__doc__)
        return 2
    mode, folder = argv
    os.makedirs(folder, exist_ok=True)
    bad = 0
    for name, (scene, scheme, options) in cases():
        got = _run(scene, scheme, options)
        path = os.path.join(folder, name + ".npz")
        if mode == "write":
            np.savez(path, **got)
            print(f"wrote {name}: {int(got['steps'])} steps")
            continue
        ref = np.load(path)
        diff = [k for k in ref.files if not np.array_equal(ref[k], got[k])]
        print(f"{name:<34} {int(got['steps']):4d} steps  "
              + ("bit-identical" if not diff else f"DIFFERS in {', '.join(diff)}"))
        bad += bool(diff)
    if mode == "check":
        print(f"{bad} case(s) differ")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
