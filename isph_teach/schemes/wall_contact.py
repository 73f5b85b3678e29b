r"""An optional kinematic wall contact: no fluid particle ends a step closer than :math:`d_c` to a
wall particle (a collision model after Koshizuka, Nobe & Oka 1998).

Why it is needed. The wall rows of the pressure system (:mod:`isph_teach.pressure.wall_rows`)
stop the water at a wall through its pressure. A thin sheet has none to give: every particle
of a sheet one or two particles thick is a free-surface particle, p = 0, and the wall particles
extrapolate about p = 0 from it, so nothing decelerates the sheet where it lands. In SPHERIC
Test 2 the jet that overtops the box lands behind it at 4-6 m/s, particles pass through the
wall particles and their pressure explodes (without the scene's mirror safeguard, delta-isph
runs away before 6 s at H/dx 16 and 32). Koshizuka, Nobe & Oka (1998, Int. J.
Numer. Meth. Fluids 26, 751-769) met the same problem in MPS with a *collision model*: two
particles closer than a collision distance that approach each other lose part of their
relative normal velocity. A wall particle does not move, so here the fluid particle alone
gives up the velocity, and the rule is predictive, so that a large step cannot jump a wall.

The rule. After the velocity correction (eq. 6), for every fluid particle i and each wall
neighbour w in turn (the order of the neighbour list), with the distance taken at the start of
the step, :math:`\mathbf e = \mathbf r_i^n - \mathbf r_w`, :math:`d = |\mathbf e|`,
:math:`\hat{\mathbf n} = \mathbf e / d`:

.. math::  v_n = \mathbf u_i^{n+1}\cdot\hat{\mathbf n}, \qquad
           v_{allowed} = \max\big((d - d_c)/\Delta t,\ 0\big), \qquad
           \text{if } -v_n > v_{allowed}:\quad
           \mathbf u_i^{n+1} \leftarrow \mathbf u_i^{n+1} + (-v_n - v_{allowed})\,\hat{\mathbf n},

so the approach to w over the step, :math:`-v_n \Delta t`, brings i no closer than
:math:`d_c` (a perfectly inelastic collision along the line to w; the velocity across that
line is kept). :math:`r_i^n = r_i^* - \Delta t\, u_i^n` (eq. 1), as the neighbour list is at
r*. The line to a wall particle is not the wall's normal unless i is right above it: a
particle that slides along a wall closer than about 0.77 dx loses some of its sliding speed
to the wall lattice (a friction the wall does not have).

The distance, ``wall_contact`` times dx, must exceed :math:`dx/\sqrt 2`: a point can stay
:math:`dx/\sqrt 2` from every particle of a square wall lattice in the middle of one of its
cells, i.e. inside the wall. 0.75 closes the lattice; a fluid particle at rest next to a wall
is one dx from the first wall layer, so the rule acts only on particles about to enter the
wall. It changes the velocity after the projection, so a corrected particle's divergence is no
longer the solved one; ``wall_contacts`` counts the corrected particles of every step. Not part
of the paper's method.
"""
import numpy as np
from numba import njit

from ..jit import JIT_FLAGS

CLOSED_LATTICE = 1.0 / np.sqrt(2.0)   # in dx: below it a particle can pass a square wall lattice
ALLOWED = f"0 (off) or a distance in dx in ({CLOSED_LATTICE:.3f}, 1]"


def allowed_distance(v):
    """Whether ``v`` (a number, in dx) is a contact distance: 0, or in (1/sqrt 2, 1]. The one
    rule behind ``Scheme.wall_contact`` and the CLI's ``--wall-contact``."""
    return v == 0 or CLOSED_LATTICE < v <= 1


@njit(**JIT_FLAGS)
def _limit_approach(start, nbr, rx, ry, is_fluid, ux, uy, un_x, un_y, dt, dc):
    n = len(start) - 1
    count = 0
    for i in range(n):
        if not is_fluid[i]:
            continue
        hit = False
        for k in range(start[i], start[i + 1]):
            if is_fluid[nbr[k]]:
                continue
            ex = rx[k] - dt * un_x[i]        # r_i^n - r_w (r_iw at r*, the wall fixed)
            ey = ry[k] - dt * un_y[i]
            d = np.sqrt(ex * ex + ey * ey)
            if d == 0.0:
                continue
            nx = ex / d
            ny = ey / d
            vn = ux[i] * nx + uy[i] * ny
            allowed = max((d - dc) / dt, 0.0)
            if -vn > allowed:
                dv = -vn - allowed
                ux[i] += dv * nx
                uy[i] += dv * ny
                hit = True
        if hit:
            count += 1
    return count


def limit_wall_approach(state, pairs, un_x, un_y, dt, distance, dx):
    """Apply the module's rule to ``state.ux, state.uy`` (u^{n+1}) in place: no fluid
    particle ends the step closer than ``distance`` dx to a wall particle. ``pairs`` are the
    step's neighbours at r*, ``un_x, un_y`` the velocities u^n. Returns how many fluid
    particles were corrected."""
    return int(_limit_approach(pairs.start, pairs.nbr, pairs.rx, pairs.ry, state.is_fluid,
                               state.ux, state.uy, un_x, un_y, float(dt),
                               float(distance) * float(dx)))
