import numpy as np
import pytest

from isph_teach.sph.neighbours import find_pairs


@pytest.fixture
def random_patch():
    """A disordered, truncated particle patch (free edges all round)."""
    rng = np.random.default_rng(42)
    dx = 0.1
    g = np.arange(12) * dx
    x, y = np.meshgrid(g, g)
    x = x.ravel() + rng.uniform(-0.3, 0.3, x.size) * dx
    y = y.ravel() + rng.uniform(-0.3, 0.3, y.size) * dx
    vol = np.full(x.size, dx * dx)
    pairs = find_pairs(x, y, 1.3 * dx)
    return x, y, vol, pairs, rng


def reference_or_skip(name):
    """Path of reference set ``name``, or skip the test with one line saying what is
    missing and how to point at it."""
    from isph_teach.scenes.reference import find_reference
    try:
        return find_reference(name)
    except FileNotFoundError as exc:
        pytest.skip(f"reference data missing: {exc}")


def pytest_collection_modifyitems(config, items):
    """The browser test last: after the unit tests, in the same pytest call."""
    items.sort(key=lambda item: item.get_closest_marker("browser") is not None)
