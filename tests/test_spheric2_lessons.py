"""The committed SPHERIC Test 2 tables as the lesson reads and draws them
(isph_teach.studies.spheric2_lessons, used by notebooks/08_spheric2.ipynb)."""
import os

import matplotlib
import numpy as np
import pytest

from isph_teach.studies import spheric2_lessons as s2

matplotlib.use("Agg")
DATA = os.path.join(os.path.dirname(__file__), "..", "data", "spheric2")


def test_read_table_keeps_empty_cells_as_nan(tmp_path):
    path = tmp_path / "t.csv"
    path.write_text("t_s,a_P3,b_P3\n0.0000,1,2\n0.0010,3,\n0.0020,,\n")
    t = s2.read_table(path)
    assert list(t) == ["t_s", "a_P3", "b_P3"]
    assert np.allclose(t["t_s"], [0, 0.001, 0.002])
    assert t["a_P3"][1] == 3 and np.isnan(t["a_P3"][2]) and np.isnan(t["b_P3"][1])
    assert s2.last_time(t, "a_P3") == pytest.approx(0.001)
    assert s2.last_time(t, "b_P3") == 0.0
    bad = tmp_path / "bad.csv"
    bad.write_text("t_s,a\n0,1,2\n")
    with pytest.raises(ValueError, match="values per row"):
        s2.read_table(bad)


def test_the_committed_tables_hold_our_runs_only():
    p3 = s2.read_table(os.path.join(DATA, "spheric2_P3.csv"))
    h2 = s2.read_table(os.path.join(DATA, "spheric2_H2.csv"))
    assert not any("experiment" in k for k in list(p3) + list(h2))
    assert np.allclose(np.diff(p3["t_s"]), 1e-3)
    # isph stopped at 1 s on purpose, the other two reached 6 s
    assert s2.last_time(p3, "isph_P3") == pytest.approx(1.0)
    assert s2.last_time(p3, "delta-isph_P3") == pytest.approx(6.0)
    assert s2.last_time(h2, "brookshaw-isph_H2") == pytest.approx(6.0)


def test_table_figure_draws_every_series_with_and_without_the_experiment():
    import matplotlib.pyplot as plt
    p3 = s2.read_table(os.path.join(DATA, "spheric2_P3.csv"))
    h2 = s2.read_table(os.path.join(DATA, "spheric2_H2.csv"))
    fig = s2.table_figure(p3, h2)
    a, b = fig.axes
    labels = [ln.get_label() for ln in a.lines if not ln.get_label().startswith("_")]
    assert labels == ["delta-isph", "brookshaw-isph", "isph"]
    assert a.get_ylim() == s2.P3_LIMITS
    plt.close(fig)
    t = np.linspace(0, 6, 601)
    exp = (t, {"P3": np.sin(t), "H2": 0.1 + 0 * t})
    fig = s2.table_figure(p3, h2, exp)
    assert "experiment (3D)" in [ln.get_label() for ln in fig.axes[1].lines]
    plt.close(fig)


def test_trimmed_png_drops_the_white_margins_only(tmp_path):
    import io

    from PIL import Image as PILImage
    a = np.full((60, 100, 3), 255, np.uint8)
    a[20:30, 40:70] = (10, 20, 200)
    path = tmp_path / "f.png"
    PILImage.fromarray(a).save(path)
    with PILImage.open(io.BytesIO(s2.trimmed_png(path, pad=2))) as im:
        assert im.size == (30 + 4, 10 + 4)
        b = np.asarray(im.convert("RGB"))
    assert (b[2:12, 2:32] == (10, 20, 200)).all()
    with PILImage.open(io.BytesIO(s2.trimmed_png(os.path.join(DATA, "spheric2_pressure_fields.png")))) as im:
        assert im.size[0] < 1936
    with PILImage.open(io.BytesIO(s2.trimmed_png(path, pad=2, max_width=17))) as im:
        assert im.size == (17, 7)
