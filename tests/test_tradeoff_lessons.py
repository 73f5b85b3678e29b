"""The helpers behind notebooks/06_speed_vs_accuracy (isph_teach.studies.tradeoff_lessons)."""
import pathlib

import pytest

from isph_teach.bench import tradeoff
from isph_teach.bench.sweep import run_point
from isph_teach.studies import tradeoff_lessons as tl

CSV = pathlib.Path(__file__).resolve().parents[1] / "data" / "bench" / "tradeoff.csv"


@pytest.fixture(scope="module")
def stored():
    return tl.read_csv(CSV)


def test_read_csv_parses_numbers_and_header(stored):
    rows, header = stored
    assert header[0].startswith("isph_teach tradeoff suite; commit ")
    assert {r["case"] for r in rows} >= {"taylor-green", "dambreak", "spheric2 H2"}
    for r in rows:
        assert all(isinstance(r[k], float) for k in tl.NUMBERS)
    assert len({tl.key_of(r) for r in rows}) == len(rows)      # every run identified once


def test_select_points_gives_the_suites_points(stored):
    rows, _ = stored
    keys = [("dambreak", "delta-isph", "rtol", 16, 0.3, 1e-4),
            ("taylor-green", "isph", "cfl", 25, 0.5, 1e-8)]
    p, q = tl.select_points(tradeoff.points(), keys)
    assert p["scene"] == "dambreak" and p["solver"] == {"rtol": 1e-4}
    assert p["timestep"] == {"cfl": 0.3}
    assert p["t_end"] == pytest.approx(0.16) and q["scheme"] == "isph" and q["cfl"] == 0.5
    # every stored row but the spheric2 ones (case 'spheric2' in the suite) has its point
    plain = [tl.key_of(r) for r in rows if not r["case"].startswith("spheric2")]
    assert len(tl.select_points(tradeoff.points(), plain)) == len(plain)
    with pytest.raises(ValueError, match="no point"):
        tl.select_points(tradeoff.points(), [("dambreak", "delta-isph", "rtol", 16, 0.3, 1e-3)])


def test_knob_effects_ratios_to_the_base_row(stored):
    rows, _ = stored
    bases = {c: v["base"] for c, v in tradeoff.CASES.items()}
    want = ("dambreak", "delta-isph", "cfl", 0.5)
    e = next(e for e in tl.knob_effects(rows, bases)
             if (e["case"], e["scheme"], e["knob"], e["value"]) == want)
    row = {tl.key_of(r): r for r in rows}
    base = row[("dambreak", "delta-isph", "resolution", 16.0, 0.3, 1e-8)]
    cfl = row[("dambreak", "delta-isph", "cfl", 16.0, 0.5, 1e-8)]
    assert e["steps_ratio"] == pytest.approx(cfl["steps"] / base["steps"])
    assert e["base"] == 0.3
    assert not any(e["value"] == e["base"] for e in tl.knob_effects(rows, bases))


def test_compare_on_synthetic_rows():
    key = dict(case="c", scheme="s", setting="cfl", resolution=8.0, cfl=0.5, rtol=1e-8)
    stored = [dict(key, error=0.2, steps=10.0, ppe_iterations_mean=5.0, wall_seconds=2.0)]
    live = [dict(key, status="completed", error=0.2, steps=10, ppe_iterations_mean=5.0,
                 wall_seconds=3.0)]
    (c,) = tl.compare(live, stored)
    assert c["error_rel_diff"] == 0 and c["steps_live"] == 10 and c["time_ratio"] == 1.5
    with pytest.raises(KeyError):
        tl.compare([dict(live[0], cfl=0.3)], stored)


def test_a_recomputed_point_matches_the_stored_row(stored):
    """Deterministic numbers of a cheap stored run (an analytic reference, no data file)."""
    rows, _ = stored
    (point,) = tl.select_points(tradeoff.points(),
                                [("elliptical-drop", "delta-isph", "resolution", 10, 0.3, 1e-8)])
    row = run_point(point)
    row["error"] = tradeoff.error_of(row)
    (c,) = tl.compare([row], rows)
    assert c["status"] == "completed"
    assert c["steps_live"] == c["steps_stored"]
    assert c["error_rel_diff"] < 1e-5 and c["iterations_rel_diff"] < 1e-5
