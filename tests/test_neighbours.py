import numpy as np

from isph_teach.neighbours import find_pairs


def _brute(x, y, rc, box=None):
    out = set()
    for i in range(len(x)):
        dx = x[i] - x
        dy = y[i] - y
        if box is not None:
            dx -= box * np.round(dx / box)
            dy -= box * np.round(dy / box)
        for j in np.flatnonzero(dx * dx + dy * dy < rc * rc):
            if j != i:
                out.add((i, int(j)))
    return out


def _pairs_set(p):
    return {(i, int(j)) for i in range(p.n) for j in p.nbr[p.start[i]:p.start[i + 1]]}


def test_open_search_equals_brute_force():
    rng = np.random.default_rng(1)
    x, y = rng.uniform(0, 1, 400), rng.uniform(0, 0.6, 400)
    p = find_pairs(x, y, 0.05)
    assert _pairs_set(p) == _brute(x, y, 0.1)
    k = p.start[3]
    j = p.nbr[k]
    assert np.isclose(p.rx[k], x[3] - x[j]) and np.isclose(p.ry[k], y[3] - y[j])


def test_periodic_search_equals_brute_force_with_minimum_image():
    rng = np.random.default_rng(2)
    x, y = rng.uniform(0, 1, 300), rng.uniform(0, 1, 300)
    p = find_pairs(x, y, 0.06, periodic=(0.0, 1.0, 0.0, 1.0, True, True))
    assert _pairs_set(p) == _brute(x, y, 0.12, box=1.0)
    assert np.max(np.hypot(p.rx, p.ry)) < 0.12
