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

from jaxpallet.model.drive import drive_energy
from jaxpallet.model.energy import power
from jaxpallet.model.kinematics import check_reachable, forward_kinematics, inverse_kinematics
from jaxpallet.model.robot import Robot
from jaxpallet.motion.grid import TimeGrid
from jaxpallet.motion.polynomial import PROFILES
from jaxpallet.motion.sampled import Motion
from jaxpallet.records import DriveEnergy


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


@partial(jax.jit, static_argnames=("law", "samples"))
def _line_drive(robot: Robot, p0, p1, duration, payload, efficiency, law: str, samples: int) -> tuple[DriveEnergy, jax.Array]:
    grid = TimeGrid.midpoint(duration, samples)
    m = line_motion(robot, p0, p1, duration, grid.t, law)
    tool = forward_kinematics(robot, m.q)
    off = jnp.max(jnp.hypot(tool[:, 0] - p0[0], tool[:, 1] - p0[1]))
    p = power(robot, m.q[:, :3], m.qd[:, :3], m.qdd[:, :3], payload=payload)
    return drive_energy(grid, p, efficiency), off


def line_drive(
    robot: Robot, p0, p1, duration: float, payload: float, efficiency: float, samples: int = 400, law: str = "poly345"
) -> tuple[DriveEnergy, float]:
    """A straight-line segment's energy in every accounting of :mod:`jaxpallet.model.drive`
    (host arrays, on a midpoint grid of ``samples`` cells) and the tool's largest distance
    (m) from the vertical line through p0: one compiled program for every segment of a
    law and grid.

    Raises:
      UnreachablePoseError: an end of the line is out of reach.
    """
    p0, p1 = jnp.asarray(p0, dtype=jnp.float64), jnp.asarray(p1, dtype=jnp.float64)
    check_reachable(robot, jnp.stack([p0, p1]))
    args = (jnp.asarray(duration, dtype=jnp.float64), jnp.asarray(payload, dtype=jnp.float64), jnp.asarray(efficiency, dtype=jnp.float64))
    drive, off = jax.device_get(_line_drive(robot, p0, p1, *args, law=law, samples=samples))
    return drive, float(off)


__all__ = ["line_drive", "line_motion"]
