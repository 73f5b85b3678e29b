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
