r"""Time-step rule (Violeau & Leroy 2015, J. Comput. Phys. 288).

.. math:: \Delta t = \min\left(C_u \frac{\sigma}{U},\; C_\nu \frac{\sigma^2}{\nu},\;
          C_g \sqrt{\sigma / |g|}\right)

with :math:`\sigma` the kernel standard deviation and :math:`U` the largest of the current
maximum fluid speed, the scene's velocity scale and the pressure velocity
:math:`\sqrt{\max|p|/\rho}` of eq. (9). The last one matters: a tank at rest has no flow
speed, yet its pressure modes oscillate with speed :math:`\sqrt{gH}`; with only the gravity
limit the hydrostatic tank at H/dx = 24 goes unstable within 0.5 s. A term whose physics is absent
(:math:`U = 0`, :math:`\nu = 0`, :math:`g = 0`) imposes no limit.
"""
import math
from dataclasses import dataclass


@dataclass(frozen=True)
class TimeStepRule:
    """Constants of the rule; ``dt`` fixes the step instead (the rule is then ignored)."""

    cfl: float = 0.3        # C_u, advective (the CFL number, --cfl)
    fourier: float = 0.4    # C_nu, viscous
    gravity: float = 0.3    # C_g, body force
    dt: float | None = None

    def __post_init__(self):
        for name in ("cfl", "fourier", "gravity"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"time-step constant {name} must be a positive number, got {v!r}")
        if self.dt is not None and not (math.isfinite(self.dt) and self.dt > 0):
            raise ValueError(f"fixed time step dt must be positive, got {self.dt!r}")

    def __call__(self, sigma, u_max, nu, g_abs):
        if self.dt is not None:
            return self.dt
        limits = []
        if u_max > 0:
            limits.append(self.cfl * sigma / u_max)
        if nu > 0:
            limits.append(self.fourier * sigma * sigma / nu)
        if g_abs > 0:
            limits.append(self.gravity * math.sqrt(sigma / g_abs))
        if not limits:
            raise ValueError(
                "nothing sets the time step: no velocity scale, no viscosity, no gravity; "
                "give a fixed step (TimeStepRule(dt=...), --dt)"
            )
        return min(limits)
