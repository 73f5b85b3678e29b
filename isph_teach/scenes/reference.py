"""Finding and reading the reference data sets (experiments, other codes' computations).

The files are not part of this repository. :func:`find_reference` looks, in order, in a
directory given by the caller, in ``$ISPH_TEACH_REFERENCE``, and in ``shared/reference``
beside the repository (``../shared/reference`` seen from the repository root).
"""
import io
import os

import numpy as np

REFERENCE_SETS = {
    "martin-moyce-2.25in": "martin_moyce1952_surge_n2-2_a2p25in_pysph.csv",
    "martin-moyce-1.125in": "martin_moyce1952_surge_n2-2_a1p125in_pysph.csv",
    "koshizuka-oka-experiment": "koshizuka_oka1996_surge_exp_pysph.csv",
    "koshizuka-oka-mps": "koshizuka_oka1996_surge_MPS_numerical_pysph.csv",
    "spheric2-experiment": "spheric_test2_kleefsman2005_exp_P1-P8_H1-H4.csv",
}
ENV_VAR = "ISPH_TEACH_REFERENCE"


def _candidates(directory):
    if directory:
        yield directory
    if os.environ.get(ENV_VAR):
        yield os.environ[ENV_VAR]
    # <repo>/isph_teach/scenes/reference.py -> <repo>
    repo = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    yield os.path.join(os.path.dirname(repo), "shared", "reference")


def find_reference(name, directory=None):
    """Path of the reference set ``name`` (a key of REFERENCE_SETS)."""
    if name not in REFERENCE_SETS:
        raise ValueError(f"unknown reference set {name!r}; choose one of {sorted(REFERENCE_SETS)}")
    tried = []
    for d in _candidates(directory):
        path = os.path.join(d, REFERENCE_SETS[name])
        if os.path.isfile(path):
            return path
        tried.append(d)
    raise FileNotFoundError(
        f"reference set {name!r} ({REFERENCE_SETS[name]}) not found in {tried}; put the "
        f"project's shared/reference folder beside the repository or set {ENV_VAR}")


def load_reference(name, directory=None):
    """(column names, 2-D array) of a reference CSV; '#' lines are its citation header."""
    with open(find_reference(name, directory)) as fh:
        lines = [line for line in fh if not line.startswith("#")]
    header = [c.strip() for c in lines[0].split(",")]
    return header, np.loadtxt(io.StringIO("".join(lines[1:])), delimiter=",", ndmin=2)


def front_comparison(T, Z, name, t_max=None, directory=None):
    """Compare a surge front Z(T) with a reference front at the reference's own times.

    Returns dict(T, Z_ref, Z, difference = Z - Z_ref, relative = Z / Z_ref - 1) over the
    reference points with T <= min(t_max, T[-1]).
    """
    _, data = load_reference(name, directory)
    limit = T[-1] if t_max is None else min(t_max, T[-1])
    m = data[:, 0] <= limit
    z = np.interp(data[m, 0], T, Z)
    return dict(T=data[m, 0], Z_ref=data[m, 1], Z=z, difference=z - data[m, 1],
                relative=z / data[m, 1] - 1.0)
