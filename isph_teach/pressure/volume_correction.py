r"""An optional volume correction of the pressure equation: a relaxed density invariance.

The projection of eq. (3) makes the discrete velocity divergence vanish, but it does not see
the particle positions: the errors of the position update add up, and a violent flow ends
with its water spread over more area than it started with (SPHERIC Test 2 at H/dx 32,
delta-isph: +4 % after 6 s). Asai et al. (2012, J. Appl. Math. 2012, 139583) add to the
right-hand side a relaxed form of the density-invariance condition of Shao & Lo (2003); in
the form used here the new velocity is asked for a divergence that brings a particle's
kernel sum :math:`C_i = \sum_j \omega_j W_{ij}` back toward its initial value :math:`C_0`
in about :math:`1/\beta` steps:

.. math::  D^-\{\mathbf u^{n+1}\}_i = \frac{\beta}{\Delta t}\,\frac{C_i - C_0}{C_0}

(a spread-out particle, :math:`C_i < C_0`, is asked to converge). Since
:math:`\mathbf u^{n+1} = \mathbf u^* - (\Delta t/\rho)\,G^+\{p\}`, the pressure equation
:math:`-D^-\{G^+\{p\}\} = -(\rho/\Delta t)\,D^-\{\mathbf u^*\}` gains
:math:`\rho\,\beta\,(C_i - C_0)/(C_0\,\Delta t^2)` on its right-hand side. Only fluid
particles with a full support get it (wall particles counted): near a free surface the
kernel sum is low because the support is cut, not because the water spread. Both
:math:`C_i` and :math:`\mathrm{div}\,\mathbf r_i = -\sum_j \omega_j \mathbf r_{ij}\cdot
\nabla W_{ij}` (2 in a full support) scale with the number density, a cut support lowers
div r more, so the test is on their ratio: :math:`\mathrm{div}\,\mathbf r_i\, C_0 / C_i
\ge 1.9` (a test on div r alone would switch the term off in water that spread by more
than 2.5 %). :math:`C_0` is the mean kernel sum over the fluid particles with
:math:`\mathrm{div}\,\mathbf r_i \ge 1.9` at t = 0 (``interior_kernel_sum`` of
:mod:`isph_teach.simulation.diagnostics` with that threshold; ``run()`` sets it), so on the initial lattice the term
is zero to within the lattice's own spread of :math:`C_i`.

A weakness of this per-step form (``volume_correction_form="per-step"``, kept to compare
with): :math:`\beta` is a fraction *per step*, so the term's
pressure grows as :math:`1/\Delta t^2` at a given volume error, and the adaptive step
(:mod:`isph_teach.schemes.timestep`) takes :math:`\sqrt{\max|p|/\rho}` as one of its
velocities. A particle with a large volume error therefore shortens the next step, which
raises its correction pressure again: with
:math:`p \propto \rho\,\beta\,\sigma^2 |C_i - C_0| / (C_0\,\Delta t^2)` the rule's pressure
velocity is :math:`\propto (\sigma/\Delta t)\sqrt{\beta\,|C_i - C_0|/C_0}`, so the ratio of
two successive steps goes as :math:`C_u / \sqrt{\beta\,|C_i - C_0|/C_0}` (:math:`C_u` the CFL
number): a constant of the discretisation decides whether it falls below 1, and a smaller
:math:`C_u` brings it closer. So a smaller CFL number can fail where the default does not
(``data/spheric2/README.md`` gives the measured case); a fixed step has no such loop.

The per-time form (``volume_correction_form="per-time"``, the default) has no such loop: :math:`\beta` is
the fraction corrected per *reference step* :math:`\Delta t_{\rm ref} = C_{\rm ref}\,\sigma/U`
(:math:`C_{\rm ref} = 0.3`, the rule's default CFL number; :math:`U` the scene's speed scale,
``Model.speed_scale``), whatever the step actually taken:

.. math::  D^-\{\mathbf u^{n+1}\}_i = \frac{\beta}{\Delta t_{\rm ref}}\,\frac{C_i - C_0}{C_0},

i.e. the per-step formula with :math:`\beta\,\Delta t/\Delta t_{\rm ref}` in place of
:math:`\beta`. Its pressure grows as :math:`1/\Delta t`, the rule's pressure velocity as
:math:`1/\sqrt{\Delta t}`, so the next step goes as :math:`\sqrt{\Delta t}`: the step settles
instead of collapsing. At :math:`\Delta t = \Delta t_{\rm ref}` the two forms agree.
"""
import numpy as np

from ..sph.operators import kernel_sum, position_divergence

FULL_SUPPORT = 1.9    # div r (C_0 / C) at or above which a support counts as full
FORMS = ("per-step", "per-time")
REFERENCE_CFL = 0.3   # C_ref of the per-time form: TimeStepRule's default cfl (a test checks)


def check_form(form):
    """``form`` if it is one of FORMS, else a ValueError naming them (the one check behind
    ``Scheme.volume_correction_form`` and :func:`step_fraction`)."""
    if form not in FORMS:
        raise ValueError(f"volume_correction_form must be one of {', '.join(FORMS)}, got {form!r}")
    return form


def step_fraction(beta, form, dt, sigma, speed):
    """The fraction of the volume error this step corrects: ``beta`` in the per-step form,
    ``beta dt / dt_ref`` with ``dt_ref = REFERENCE_CFL sigma / speed`` in the per-time form
    (``speed``: the scene's speed scale, > 0)."""
    if check_form(form) == "per-step":
        return beta
    if not speed > 0:
        raise ValueError("the per-time volume correction needs a speed scale > 0 (the scene's "
                         "velocity or pressure scale); use volume_correction_form='per-step'")
    return beta * dt * speed / (REFERENCE_CFL * sigma)


def volume_correction_rhs(pairs, vol, is_fluid, fixed, w0, rho, dt, beta, c_ref):
    """rho beta (C_i - C_0) / (C_0 dt^2) on solved fluid rows with a full support
    (div r_i C_0 / C_i >= FULL_SUPPORT), 0 elsewhere."""
    c = kernel_sum(pairs, vol, w0, np.ones(pairs.n, np.bool_))
    rows = is_fluid & ~fixed & (position_divergence(pairs, vol) * c_ref >= FULL_SUPPORT * c)
    return np.where(rows, rho * beta * (c - c_ref) / (c_ref * dt * dt), 0.0)
