"""The standard pictures, shared by notebooks, the demo and the CLI. Every function takes
an optional ``ax`` and returns it."""
import matplotlib.pyplot as plt
import numpy as np


def _ax(ax, figsize=(5, 4)):
    if ax is None:
        _, ax = plt.subplots(figsize=figsize)
    return ax


def particles(result_or_state, field="pressure", ax=None, vmin=None, vmax=None, size=None,
              title=None, colorbar=True, values=None, label=None, cmap="viridis"):
    """Fluid particles coloured by ``pressure``, ``speed`` or given ``values`` (one per fluid
    particle); wall particles in grey."""
    s = getattr(result_or_state, "state", result_or_state)
    ax = _ax(ax)
    f = s.is_fluid
    size = size or max(2.0, 6000.0 / max(s.n, 1))
    ax.scatter(s.x[~f], s.y[~f], s=size, c="0.75", marker="s", linewidths=0)
    if values is None:
        values = s.p[f] if field == "pressure" else np.hypot(s.ux[f], s.uy[f])
        label = label or ("p [Pa]" if field == "pressure" else "|u| [m/s]")
    sc = ax.scatter(s.x[f], s.y[f], s=size, c=values, cmap=cmap, vmin=vmin, vmax=vmax,
                    linewidths=0)
    if colorbar:
        plt.colorbar(sc, ax=ax, label=label)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    if title:
        ax.set_title(title)
    return ax


def iterations(results, ax=None):
    """Pressure-solver iterations per step for one or more results."""
    ax = _ax(ax, (6, 3))
    for r in results if isinstance(results, (list, tuple)) else [results]:
        h = r.history_arrays()
        ax.plot(h["t"], h["ppe_iterations"], label=r.scheme.describe())
    ax.set_xlabel("t [s]")
    ax.set_ylabel("PPE iterations")
    ax.legend()
    return ax


def probe_series(results, name, ax=None, reference=None, label_ref="reference"):
    """A probe's time series for one or more results, with optional (t, value) reference."""
    ax = _ax(ax, (6, 3))
    for r in results if isinstance(results, (list, tuple)) else [results]:
        ax.plot(r.probes["t"], r.probes[name], label=r.scheme.describe())
    if reference is not None:
        ax.plot(reference[0], reference[1], "k.", ms=3, label=label_ref)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(name)
    ax.legend()
    return ax


def pressure_profile(result, exact=None, ax=None):
    """Pressure against height, with the exact profile if given (a function of y)."""
    s = result.state
    f = s.is_fluid
    ax = _ax(ax, (4, 4))
    ax.plot(s.p[f], s.y[f], ".", ms=2, label=result.scheme.describe())
    if exact is not None:
        y = np.linspace(s.y[f].min(), s.y[f].max(), 50)
        ax.plot(exact(y), y, "k-", label="exact")
    ax.set_xlabel("p [Pa]")
    ax.set_ylabel("y [m]")
    ax.legend()
    return ax
