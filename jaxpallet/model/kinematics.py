"""Forward and inverse kinematics of the MD1200-YJ (docs/reference/model.md §1).

Joint angles ``q = (θ1, θ2, θ3, θ4)``: waist angle, big-arm elevation above the
horizontal, absolute forearm angle (the parallelogram drive makes it absolute), tool yaw
relative to the waist. A pose is ``(X, Y, Z, Φ)``: the tool point in the base frame (m)
and the tool yaw in the base frame (rad). The parallelograms keep the flange horizontal.

In the arm plane (radial r, height z), with the shoulder S = (a, h):
elbow E = S + L2 (cos θ2, sin θ2), wrist W = E − L3 (cos θ3, sin θ3),
tool = W + (e_r, −e_z), θ4 = Φ − θ1.

All functions broadcast over leading axes: q and pose have shape (..., 4).
"""

from __future__ import annotations

from functools import partial

import jax
import jax.numpy as jnp
import numpy as np

from jaxpallet._pytree import array_module
from jaxpallet.errors import UnreachablePoseError
from jaxpallet.model.robot import Robot

Point = tuple[jax.Array, jax.Array]
"""A point of the arm plane as separate (r, z) arrays, metres.

Points are pairs of arrays rather than (..., 2) arrays so that, under ``vmap``, every
operation runs over the batch as its minor axis (a tenfold speed-up over small stacked
axes on CPU)."""


def arm_plane_points(robot: Robot, theta2: jax.Array, theta3: jax.Array) -> dict[str, Point]:
    """Points of the arm in its plane, each (r, z) in metres.

    Args:
      theta2, theta3: big-arm elevation θ2 and absolute forearm angle θ3, rad (any shape).

    Returns:
      ``S`` shoulder, ``E`` elbow, ``W`` wrist, ``tool`` tool point, ``D`` the drive arm's
      far end (D = S + l_d (cos θ3, sin θ3), where the balancing weight sits).
    """
    g = robot.geometry
    c2, s2, c3, s3 = jnp.cos(theta2), jnp.sin(theta2), jnp.cos(theta3), jnp.sin(theta3)
    S = (g.shoulder_radius + 0.0 * c2, g.shoulder_height + 0.0 * c2)
    E = (S[0] + g.big_arm_length * c2, S[1] + g.big_arm_length * s2)
    W = (E[0] - g.forearm_length * c3, E[1] - g.forearm_length * s3)
    tool = (W[0] + g.flange_radius, W[1] - g.flange_drop)
    D = (S[0] + g.drive_arm_length * c3, S[1] + g.drive_arm_length * s3)
    return {"S": S, "E": E, "W": W, "tool": tool, "D": D}


@jax.jit
def forward_kinematics(robot: Robot, q: jax.Array) -> jax.Array:
    """Pose of the tool from the joint angles.

    Args:
      q: (..., 4) joint angles θ1..θ4, rad.

    Returns:
      (..., 4) pose (X, Y, Z, Φ): metres, metres, metres, rad.
    """
    q = jnp.asarray(q)
    r, z = arm_plane_points(robot, q[..., 1], q[..., 2])["tool"]
    return jnp.stack([r * jnp.cos(q[..., 0]), r * jnp.sin(q[..., 0]), z, q[..., 0] + q[..., 3]], axis=-1)


def reach(robot: Robot) -> tuple[float, float]:
    """Inner and outer limits of the shoulder-to-wrist distance d, metres."""
    L2, L3 = float(robot.geometry.big_arm_length), float(robot.geometry.forearm_length)
    return abs(L2 - L3), L2 + L3


def _wrist_offset(robot: Robot, pose: jax.Array) -> tuple[jax.Array, jax.Array, jax.Array]:
    g = robot.geometry
    xp = array_module(pose, g)
    r = xp.hypot(pose[..., 0], pose[..., 1]) - (xp.asarray(g.shoulder_radius) + xp.asarray(g.flange_radius))
    z = pose[..., 2] - (xp.asarray(g.shoulder_height) - xp.asarray(g.flange_drop))
    return r, z, xp.hypot(r, z)


def check_reachable(robot: Robot, pose: jax.Array) -> None:
    """Raise :class:`UnreachablePoseError` if any pose lies outside the workspace.

    A pose is reachable when the shoulder-to-wrist distance d satisfies
    |L2 − L3| < d <= L2 + L3 (d = 0 is the folded singularity).
    """
    pose = np.asarray(pose, dtype=float)
    if not np.all(np.isfinite(pose)):
        raise UnreachablePoseError(f"pose {pose.tolist()} is not finite")
    _, _, d = (np.asarray(x) for x in _wrist_offset(robot, pose))
    inner, outer = reach(robot)
    bad = np.flatnonzero(np.atleast_1d((d > outer + 1e-12) | (d <= inner + 1e-12)))
    if bad.size:
        flat = pose.reshape(-1, 4)[bad[0]]
        d0 = np.atleast_1d(d).reshape(-1)[bad[0]]
        shown = ", ".join(f"{v:.4g}" for v in flat)
        raise UnreachablePoseError(
            f"pose (X, Y, Z, Φ) = ({shown}) is unreachable: shoulder-to-wrist distance "
            f"d = {d0:.4f} m is outside the reach ({inner:.3f} m, {outer:.3f} m]"
        )


def inverse_kinematics(robot: Robot, pose: jax.Array, elbow_up: bool = True) -> jax.Array:
    """Joint angles that put the tool at a pose (elbow-up branch by default).

    θ1 = atan2(Y, X); θ2 = atan2(z, r) ± acos((L2² + d² − L3²) / (2 L2 d)), with (r, z)
    the wrist relative to the shoulder and d its distance; θ3 from E − W; θ4 = Φ − θ1.

    Args:
      pose: (..., 4) (X, Y, Z, Φ) in metres and rad.
      elbow_up: the branch with the elbow above the shoulder-wrist line.

    Returns:
      (..., 4) joint angles, rad.

    Raises:
      UnreachablePoseError: a (concrete) pose is out of reach; it names the pose and the
        reach. Under ``jit`` the check cannot run and an unreachable pose gives NaN.
    """
    pose = jnp.asarray(pose)
    if not isinstance(pose, jax.core.Tracer) and not isinstance(robot.geometry.big_arm_length, jax.core.Tracer):
        check_reachable(robot, pose)
    return _inverse_kinematics(robot, pose, elbow_up)


@partial(jax.jit, static_argnames="elbow_up")
def _inverse_kinematics(robot: Robot, pose: jax.Array, elbow_up: bool) -> jax.Array:
    g = robot.geometry
    L2, L3 = g.big_arm_length, g.forearm_length
    th1 = jnp.arctan2(pose[..., 1], pose[..., 0])
    r, z, d = _wrist_offset(robot, pose)
    alpha = jnp.arccos((L2**2 + d**2 - L3**2) / (2.0 * L2 * d))
    th2 = jnp.arctan2(z, r) + (alpha if elbow_up else -alpha)
    er, ez = L2 * jnp.cos(th2), L2 * jnp.sin(th2)
    th3 = jnp.arctan2(ez - z, er - r)
    # θ3 on the branch's side of θ2, so that neighbouring poses get neighbouring angles
    # (atan2 alone jumps by 2π where the forearm points straight back, e.g. high poses).
    gap = jnp.mod(th3 - th2, 2.0 * jnp.pi) if elbow_up else -jnp.mod(th2 - th3, 2.0 * jnp.pi)
    th3 = th2 + gap
    return jnp.stack([th1, th2, th3, pose[..., 3] - th1], axis=-1)
