import numpy as np

from isph_teach.sph.neighbours import find_pairs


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


def test_walls_far_from_the_fluid_get_no_list_and_nothing_else_changes():
    from isph_teach.scenes import make_scene
    from isph_teach.pressure.wall_rows import wall_levels
    sc = make_scene("dambreak", 12)          # a closed tank: the lid is far from the water
    model, st = sc.build(6)
    f = st.is_fluid
    full = find_pairs(st.x, st.y, model.h)
    part = find_pairs(st.x, st.y, model.h, fluid=f)
    rows_full = np.diff(full.start)
    rows_part = np.diff(part.start)
    level = wall_levels(full.start, full.nbr, f, True)
    kept = rows_part > 0
    assert np.all(kept[f]) and np.all(kept[level > 0])      # every row the scheme reads
    assert (~kept & ~f).sum() > 0.3 * (~f).sum()            # and far fewer wall rows
    for i in np.flatnonzero(kept)[::7]:
        a = slice(full.start[i], full.start[i + 1])
        b = slice(part.start[i], part.start[i + 1])
        assert np.array_equal(full.nbr[a], part.nbr[b]) and np.array_equal(full.f[a], part.f[b])
    assert np.array_equal(rows_full[kept], rows_part[kept])
    assert np.array_equal(wall_levels(part.start, part.nbr, f, True), level)
    # a scheme that reaches one support into the walls (no delta term) needs level 1 only
    one = find_pairs(st.x, st.y, model.h, fluid=f, reach=1)
    level1 = wall_levels(full.start, full.nbr, f, False)
    assert np.all(np.diff(one.start)[level1 > 0] > 0)
    assert np.array_equal(wall_levels(one.start, one.nbr, f, False), level1)


def test_nearest_pair_distance_is_the_closest_included_pair_across_a_periodic_seam():
    """The closest fluid pair, with wall-wall and fluid-wall pairs left out, and the
    minimum image across a periodic boundary counted."""
    from isph_teach.sph.neighbours import nearest_pair_distance
    rng = np.random.default_rng(3)
    x, y = rng.uniform(0.1, 0.9, 200), rng.uniform(0.1, 0.9, 200)
    fluid = np.arange(200) < 150
    x[150], y[150] = x[0] + 1e-4, y[0]              # a wall particle next to a fluid one
    x[151], y[151] = x[152] + 2e-4, y[152]          # two wall particles
    x[10], y[10] = 0.9995, 0.5                      # a fluid pair across x = 0 / 1
    x[11], y[11] = 0.0003, 0.5 + 3e-4
    brute = min(np.hypot(*[(a - a[:, None]) - np.round(a - a[:, None]) for a in (x, y)])
                [np.ix_(fluid, fluid)][~np.eye(150, dtype=bool)])
    p = find_pairs(x, y, 0.05, periodic=(0.0, 1.0, 0.0, 1.0, True, True))
    d = nearest_pair_distance(p, fluid)
    assert d == brute and abs(d - np.hypot(8e-4, 3e-4)) < 1e-12
