r"""The checkerboard (odd/even) mode of the D-G+ pressure matrix on a regular lattice.

A periodic n x n lattice of spacing dx (no walls, no free surface) is the cleanest place
to see why unstabilised ISPH checkerboards. With the package's own matrix

.. math:: A_\delta = -D^-\{G^+\{\cdot\}\} - \delta\,\bigl(L\{\cdot\} - D^+\{G^-\{\cdot\}\}\bigr)

(eqs. 3 and 11-12 of De Leffe et al.; :class:`isph_teach.pressure.system.AdjointPressureEquation`),
the stiffness of a pressure pattern p is its Rayleigh quotient

.. math:: R(p) = \frac{p^T A_\delta\, p}{p^T p},

the energy the pressure equation charges for p. For the checkerboard
:math:`p_{ab} = (-1)^{a+b}` (lattice indices a, b) and :math:`\delta = 0` it is zero (to
round-off): in :math:`G^+\{p\}_i = \sum_j \omega_j (p_j + p_i) \nabla W_{ij}` a neighbour
at an odd lattice offset has :math:`p_j + p_i = 0`, one at an even offset has
:math:`p_j + p_i = 2 p_i`, and the even ones come in mirror pairs
:math:`\pm\mathbf r_{ij}` whose :math:`\nabla W_{ij}` cancel. The compact (Brookshaw)
Laplacian :math:`L` reads :math:`p_i - p_j` instead, which is :math:`2 p_i` at every odd
offset: large. The delta term is :math:`L - D^+G^-`, compact minus wide, so it charges
the checkerboard and leaves smooth fields almost alone.

On the periodic lattice every operator is translation invariant, so a Fourier mode
:math:`e^{i\mathbf k\cdot\mathbf r}` is an eigenvector, with eigenvalue (the symbol)

.. math:: \lambda_{\rm wide}(\mathbf k) = \Bigl|\sum_j \omega_j \nabla W_{ij}\,
          \sin(\mathbf k\cdot\mathbf r_{ij})\Bigr|^2, \qquad
          \lambda_{\rm compact}(\mathbf k) = \sum_j 2\,\omega_j\, |F_{ij}|\,
          \bigl(1 - \cos(\mathbf k\cdot\mathbf r_{ij})\bigr),

for :math:`-D^-G^+` and :math:`-L` (:math:`\nabla W_{ij} = F_{ij}\mathbf r_{ij}`). There
:math:`\sum_j \omega_j\nabla W_{ij} = 0`, so :math:`G^+ = G^-` and
:math:`A_\delta = (1-\delta)(-D^-G^+) + \delta(-L)`:
:math:`\lambda_\delta = (1-\delta)\lambda_{\rm wide} + \delta\lambda_{\rm compact}`. At the
checkerboard, :math:`\mathbf k = (\pi/dx, \pi/dx)`, every :math:`\sin(\mathbf k\cdot
\mathbf r_{ij})` is :math:`\sin(\pi\cdot\text{integer}) = 0`.

Functions: :func:`periodic_lattice`, the modes (:func:`checkerboard`, :func:`stripes`,
:func:`smooth_mode`), :func:`pressure_matrix` (the package's assembly),
:func:`rayleigh_quotient`, :func:`lowest_modes`, :func:`odd_even_fraction`,
:func:`lattice_symbols`, :func:`gradient_plus_pairs` (the pair contributions to G+) and,
for a run's particles, :func:`pressure_fluctuation` (p minus its kernel average: where a
checkerboard is).
"""
from dataclasses import dataclass

import numpy as np

from ..pressure.system import AdjointPressureEquation
from ..sph.kernels import kernel_code
from ..sph.neighbours import PairList, find_pairs
from ..sph.operators import shepard_average


@dataclass
class Lattice:
    """A periodic square lattice: positions, lattice indices, spacing, pairs, volumes."""

    x: np.ndarray
    y: np.ndarray
    a: np.ndarray       # lattice index along x (0 ... n-1)
    b: np.ndarray       # lattice index along y
    n: int
    length: float
    dx: float
    h: float
    pairs: PairList
    vol: np.ndarray

    @property
    def size(self):
        return len(self.x)

    def grid(self, values):
        """``values`` (one per particle) as an n x n array indexed [b, a] (rows = y), for
        imshow with origin='lower'."""
        out = np.empty((self.n, self.n))
        out[self.b, self.a] = values
        return out


def periodic_lattice(n=24, length=1.0, h_factor=1.3, kernel="wendland_c2"):
    """An n x n lattice at cell centres of the periodic box [0, L]^2, dx = L / n,
    h = h_factor dx, volumes dx^2, and its pairs (minimum image).

    ``n`` must be even (the checkerboard and the stripes must be periodic too) and the box
    must hold three kernel supports (``find_pairs`` checks it).
    """
    n = int(n)
    if n < 2 or n % 2:
        raise ValueError(f"n must be an even number >= 2 (the odd/even modes must be "
                         f"periodic), got {n}")
    dx = length / n
    a, b = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    a, b = a.ravel(), b.ravel()
    x = dx * (a + 0.5)
    y = dx * (b + 0.5)
    h = h_factor * dx
    pairs = find_pairs(x, y, h, kernel_code(kernel), (0.0, length, 0.0, length, True, True))
    return Lattice(x, y, a, b, n, float(length), dx, h, pairs, np.full(len(x), dx * dx))


def checkerboard(lat):
    """The checkerboard mode p_ab = (-1)^(a+b)."""
    return (-1.0) ** (lat.a + lat.b)


def stripes(lat, axis="x"):
    """The two other odd/even modes: (-1)^a (``axis='x'``) or (-1)^b (``'y'``)."""
    return (-1.0) ** (lat.a if axis == "x" else lat.b)


def smooth_mode(lat, waves=1):
    """The smoothest non-constant periodic mode: sin(2 pi waves x / L) (one sine across the
    box for waves = 1; continuous -laplacian eigenvalue (2 pi waves / L)^2)."""
    return np.sin(2.0 * np.pi * waves * lat.x / lat.length)


def pressure_matrix(lat, delta=0.0, method="direct-numba", renormalise=False):
    """The package's pressure matrix A_delta on the lattice (all particles fluid, no walls):
    ``AdjointPressureEquation(delta, renormalise).assemble(...).A``, i.e.
    -D-{G+{p}} - delta (L{p} - D+{G-{p}}), as CSR. ``method``: 'direct-numba' (the
    assembly a run uses) or 'products' (the sparse products of the operator matrices)."""
    n = lat.size
    zeros = np.zeros(n)
    system = AdjointPressureEquation(delta=delta, renormalise=renormalise).assemble(
        lat.pairs, lat.vol, np.ones(n, np.bool_), np.zeros(n, np.int64), zeros, zeros,
        1000.0, 1e-3, (0.0, -9.81), method=method)
    return system.A


def rayleigh_quotient(A, p):
    """R(p) = p^T A p / p^T p (units of A: 1/m^2 for the pressure matrix)."""
    p = np.asarray(p, np.float64)
    return float(p @ (A @ p) / (p @ p))


def lowest_modes(A, k=12):
    """The k smallest eigenvalues (ascending) and their eigenvectors (columns) of the
    symmetric part (A + A^T)/2, by dense ``numpy.linalg.eigh`` (small lattices only).

    On the periodic lattice the eigenvalues come in degenerate groups (symmetries of the
    square lattice), so the eigenvector of a group is any basis of its space."""
    M = A.toarray() if hasattr(A, "toarray") else np.asarray(A)
    w, V = np.linalg.eigh(0.5 * (M + M.T))
    return w[:k], V[:, :k]


def odd_even_fraction(lat, v):
    """Fraction of v's energy (sum of |FFT|^2 over the lattice) at wavenumbers nearer the
    odd/even end than the smooth end in x or y (|k_a| > n/4 or |k_b| > n/4): 0 for a
    smooth field, 1 for a checkerboard, a stripe or any slowly modulated version of them."""
    F = np.abs(np.fft.fft2(lat.grid(v))) ** 2
    k = np.abs(np.fft.fftfreq(lat.n) * lat.n)
    kb, ka = np.meshgrid(k, k, indexing="ij")
    rough = (ka > lat.n / 4) | (kb > lat.n / 4)
    total = F.sum()
    return float(F[rough].sum() / total) if total > 0 else 0.0


def lattice_symbols(lat, kx, ky, i=0):
    r"""(wide, compact): the eigenvalues of -D-G+ and of -L for the Fourier mode
    exp(i k.r), k = (kx, ky), read from particle ``i``'s neighbours:

    wide = |sum_j omega_j grad W_ij sin(k.r_ij)|^2,
    compact = sum_j 2 omega_j |F_ij| (1 - cos(k.r_ij)), with grad W_ij = F_ij r_ij.

    The delta matrix's eigenvalue is (1 - delta) wide + delta compact (module docstring).
    """
    p = lat.pairs
    s = slice(p.start[i], p.start[i + 1])
    rx, ry, f = p.rx[s], p.ry[s], p.f[s]
    om = lat.vol[p.nbr[s]]
    phase = kx * rx + ky * ry
    gx = np.sum(om * f * rx * np.sin(phase))
    gy = np.sum(om * f * ry * np.sin(phase))
    wide = gx * gx + gy * gy
    compact = np.sum(2.0 * om * np.abs(f) * (1.0 - np.cos(phase)))
    return float(wide), float(compact)


def gradient_plus_pairs(lat, p, i):
    """The terms of G+{p}_i = sum_j omega_j (p_j + p_i) grad W_ij, one per neighbour j of
    particle ``i``: (offsets r_ij / dx as an (m, 2) array, terms as an (m, 2) array).
    Their sum is ``gradient_plus(...)`` at i."""
    q = lat.pairs
    s = slice(q.start[i], q.start[i + 1])
    j = q.nbr[s]
    c = lat.vol[j] * (p[j] + p[i]) * q.f[s]
    terms = np.column_stack([c * q.rx[s], c * q.ry[s]])
    offsets = np.column_stack([q.rx[s], q.ry[s]]) / lat.dx
    return offsets, terms


def pressure_fluctuation(state, model):
    """p_i minus its Shepard average sum_j omega_j p_j W_ij / sum_j omega_j W_ij (i itself
    and all neighbours, wall particles with their pressures included), on the fluid
    particles, divided by the scene's pressure scale (rho g H).

    ``state``: a State or a snapshot-like object (x, y, p, is_fluid); volumes are dx^2.
    A checkerboard shows as alternating signs; a smooth field, even a steep one, gives
    almost zero. Its RMS is close to the run's pressure-noise index (which averages over
    fluid and pressure-carrying wall neighbours only)."""
    x = np.ascontiguousarray(state.x, np.float64)
    y = np.ascontiguousarray(state.y, np.float64)
    p = np.ascontiguousarray(state.p, np.float64)
    f = np.asarray(state.is_fluid, np.bool_)
    pairs = find_pairs(x, y, model.h, model.kernel_code, model.periodic)
    vol = np.full(len(x), model.dx ** 2)
    smooth = shepard_average(pairs, vol, p, model.w0, np.ones(len(x), np.bool_))
    return (p[f] - smooth[f]) / model.pressure_scale
