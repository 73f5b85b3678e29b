"""The committed SPHERIC Test 2 tables, read and drawn for the lesson notebooks/08_spheric2.

``data/spheric2/spheric2_P3.csv`` and ``spheric2_H2.csv`` hold our runs' P3 [Pa] and H2 [m]
on a 1 kHz grid (``t_s`` and one column per scheme and reading, empty after a run's end;
written by :func:`isph_teach.scenes.spheric2.figures.series_csv`). They hold no experimental
values: the experiment is read at run time with
:func:`isph_teach.scenes.spheric2.metrics.experiment` and passed in.

* :func:`read_table`: a table as arrays (NaN where a run had ended);
* :func:`table_figure`: the paper's Figs. 3 (P3) and 4 (H2) redrawn from the two tables,
  with the experiment when it is given;
* :func:`trimmed_png`: a committed figure without its white margins (PNG bytes), so that it
  fills the notebook's width.
"""
import csv

import numpy as np

P3_LIMITS = (-4000.0, 16000.0)   # Pa: shows the signal, not isph's impact spikes (to ~90 kPa)


def read_table(path):
    """{column: float array} of a 1 kHz table (``t_s`` first); empty cells are NaN."""
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    if len(rows) < 2:
        raise ValueError(f"{path}: no data rows")
    names = rows[0]
    data = np.array([[float(v) if v != "" else np.nan for v in r] for r in rows[1:]])
    if data.shape[1] != len(names):
        raise ValueError(f"{path}: {data.shape[1]} values per row for {len(names)} columns")
    return {n: data[:, k] for k, n in enumerate(names)}


def last_time(table, column):
    """The last time with a value in ``column`` (a run's end)."""
    ok = np.isfinite(table[column])
    return float(table["t_s"][ok][-1]) if ok.any() else float("nan")


def table_figure(p3, h2, exp=None, schemes=("delta-isph", "brookshaw-isph", "isph"),
                 p3_limits=P3_LIMITS):
    """Figure with two panels: P3 and H2 (wetted length) of each scheme from the tables
    ``p3`` and ``h2`` (:func:`read_table`), and the experiment ``exp`` = (t, {name: series})
    in black when given. A run that ended early is marked by a dot at its last value."""
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(2, 1, figsize=(9, 5.4), sharex=True, layout="constrained")
    colours = dict(zip(schemes, ("tab:blue", "tab:orange", "tab:green")))
    t_max = float(np.nanmax(p3["t_s"]))
    for ax, table, name, unit in ((axes[0], p3, "P3", "Pa"), (axes[1], h2, "H2", "m")):
        if exp is not None and name in exp[1]:
            keep = exp[0] <= t_max
            ax.plot(exp[0][keep], exp[1][name][keep], color="k", lw=0.8,
                    label="experiment (3D)")
        for s in schemes:
            col = f"{s}_{name}"
            if col not in table:
                continue
            ax.plot(table["t_s"], table[col], lw=0.7, color=colours[s], label=s)
            end = last_time(table, col)
            if end < t_max - 1e-9:
                ok = np.isfinite(table[col])
                ax.plot(end, table[col][ok][-1], "o", ms=3, color=colours[s])
        ax.set_ylabel(f"{name} [{unit}]")
        ax.legend(fontsize=7.5, ncol=4, loc="upper right")
    axes[0].set_ylim(*p3_limits)
    axes[1].set_ylim(bottom=0.0)
    axes[1].set_xlabel("t [s]")
    return fig


def trimmed_png(path, pad=6, max_width=None):
    """PNG bytes of the image at ``path`` cropped to its non-white content (plus ``pad``
    pixels), scaled down to ``max_width`` pixels if it is wider, and stored with a
    256-colour palette (a third of the bytes; the figures use far fewer colours), for
    ``IPython.display.Image(data=...)``."""
    import io

    from PIL import Image as PILImage
    with PILImage.open(path) as im:
        rgb = np.asarray(im.convert("RGB"))
        ink = np.nonzero((rgb < 250).any(axis=2))
        if len(ink[0]) == 0:
            box = (0, 0, rgb.shape[1], rgb.shape[0])
        else:
            box = (max(int(ink[1].min()) - pad, 0), max(int(ink[0].min()) - pad, 0),
                   min(int(ink[1].max()) + pad + 1, rgb.shape[1]),
                   min(int(ink[0].max()) + pad + 1, rgb.shape[0]))
        part = im.crop(box)
        if max_width is not None and part.width > max_width:
            part = part.resize((int(max_width), round(part.height * max_width / part.width)),
                               PILImage.LANCZOS)
        out = io.BytesIO()
        part.convert("RGB").quantize(colors=256).save(out, format="PNG", optimize=True)
    return out.getvalue()
