"""Dam break in the Koshizuka & Oka geometry against reference fronts (shared/reference)."""
import math

import numpy as np
import pytest

from isph_teach import run
from isph_teach.scenes.reference import find_reference, front_comparison

from conftest import reference_or_skip


def test_reference_lookup_order_and_errors(tmp_path, monkeypatch):
    with pytest.raises(ValueError, match="unknown reference set"):
        find_reference("nope")
    user = tmp_path / "user"
    env = tmp_path / "env"
    for d in (user, env):
        d.mkdir()
        (d / "koshizuka_oka1996_surge_MPS_numerical_pysph.csv").write_text("# x\nT,Z\n0,1\n")
    monkeypatch.setenv("ISPH_TEACH_REFERENCE", str(env))
    assert find_reference("koshizuka-oka-mps", directory=str(user)).startswith(str(user))
    assert find_reference("koshizuka-oka-mps").startswith(str(env))


def test_front_tracks_koshizuka_oka_mps_at_coarse_resolution():
    reference_or_skip("koshizuka-oka-mps")
    a, g = 0.146, 9.81
    t_end = 2.8 / math.sqrt(2 * g / a)
    r = run("dambreak", "delta-isph", resolution=16, t_end=t_end,
            params=dict(column_width=a, tank_length=4 * a))
    T, Z = np.array(r.series["T"]), np.array(r.series["Z"])
    cmp = front_comparison(T, Z, "koshizuka-oka-mps", t_max=2.8)
    assert len(cmp["T"]) >= 15
    assert np.max(np.abs(cmp["difference"])) < 0.1


def test_the_default_holds_the_wall_impact_dam_break_to_T8():
    """Issue 16, item 5: the dam break that hits a wall (2H x H column, 5.366 H tank), 64
    particles per column width, to T = 8. delta-isph's default (the three options the scene
    recommends) completes with the water's volume within 2 % and no fluid pair closer than
    0.1 dx; the paper's scheme (PAPER_ONLY) ran away here at T = 6.7 on one machine and at
    5.8 on another (data/bench/README.md), which a test cannot pin."""
    from isph_teach.scenes.wall_impact import time_scale, wall_impact_scene
    scene = wall_impact_scene(32)
    r = run(scene, "delta-isph", t_end=8.0 / time_scale(scene))
    s = r.summary()
    assert (r.scheme.wall_contact, r.scheme.pair_separation, r.scheme.volume_correction) \
        == (0.75, 0.5, 0.02)
    assert s["status"] == "completed" and s["resolution"] == 64
    assert abs(s["volume_change"]) < 0.02 and s["min_fluid_distance_dx"] > 0.1
