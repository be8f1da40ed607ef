"""The vertical segments of a pick-and-place cycle: straight lines in operating space.

A case leaves the pick point straight up and arrives at the place point straight down
(docs/reference/model.md §10). Such a segment is a straight line from pose p0 to p1 followed with a
rest-to-rest time scaling s(t) (3-4-5, or 4-5-6-7 for zero jerk at the ends):

    pose(t) = p0 + s(t/T) (p1 − p0),    q(t) = IK(pose(t)),

so the tool stays on the line (to rounding) and q̇, q̈ and the jerk, the time derivatives
of q(t) taken by forward-mode autodiff, are 0, 0 and finite at both ends: the segment joins
a rest-to-rest transfer with continuous position, velocity and acceleration. Its energy is
the paper's model on a midpoint grid, with the payload it carries.
"""

from __future__ import annotations

from functools import partial

import jax
import jax.numpy as jnp

from jaxpallet.model.energy import Energy, energy
from jaxpallet.model.kinematics import check_reachable, inverse_kinematics
from jaxpallet.model.robot import Robot
from jaxpallet.motion.grid import TimeGrid
from jaxpallet.motion.polynomial import PROFILES
from jaxpallet.motion.sampled import Motion


@partial(jax.jit, static_argnames="law")
def line_motion(robot: Robot, p0: jax.Array, p1: jax.Array, duration: jax.Array, t: jax.Array, law: str = "poly345") -> Motion:
    """q, q̇, q̈ and jerk (each (N, 4)) of the straight line p0 → p1 in ``duration`` at times t.

    The poses must be reachable all along (the caller checks both ends; the workspace is
    convex in height at fixed radius, so a vertical line between reachable points is too).
    """

    def q_of(time):
        s = PROFILES[law](jnp.clip(time / duration, 0.0, 1.0))[0]
        return inverse_kinematics(robot, p0 + s * (p1 - p0))  # traced: no reach check here

    d1 = jax.jacfwd(q_of)
    d2 = jax.jacfwd(d1)
    d3 = jax.jacfwd(d2)
    one = lambda time: (q_of(time), d1(time), d2(time), d3(time))
    q, qd, qdd, jerk = jax.vmap(one)(t)
    return Motion(q=q, qd=qd, qdd=qdd, jerk=jerk)


def line_energy(
    robot: Robot, p0, p1, duration: float, payload: float, samples: int = 400, law: str = "poly345"
) -> tuple[Energy, TimeGrid, Motion]:
    """The energy (fields (3,), J) of a straight-line segment, its grid and motion.

    Raises:
      UnreachablePoseError: an end of the line is out of reach.
    """
    p0, p1 = jnp.asarray(p0, dtype=jnp.float64), jnp.asarray(p1, dtype=jnp.float64)
    check_reachable(robot, jnp.stack([p0, p1]))
    grid = TimeGrid.midpoint(duration, samples)
    m = line_motion(robot, p0, p1, jnp.asarray(duration, dtype=jnp.float64), grid.t, law)
    return energy(robot, grid, m.q, m.qd, m.qdd, payload=payload), grid, m


__all__ = ["line_energy", "line_motion"]
