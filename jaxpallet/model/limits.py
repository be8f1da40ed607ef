"""The robot's limits: which are enforced, their bounds per joint, and the feasibility check.

The paper's energy model has no limits, so an optimiser may pick motions the robot cannot
run (docs/reference/model.md §9). Five limits per joint (waist, shoulder, elbow):

- ``speed``: motor speed |θ̇| n <= the motor's maximum speed;
- ``motor_torque``: |τ_motor| = |τ| / n <= the motor's peak torque;
- ``rms_torque``: the RMS of τ_motor over the motion <= the motor's rated torque;
- ``reducer_torque``: |τ| (joint side) <= the reducer's allowable acceleration torque
  (conservative: the reducer's own friction is counted as if it passed its output);
- ``jerk``: |θ⃛| <= a bound given per joint (``limits.jerk``), as a ratio to the 3-4-5 law's
  own peak jerk on the same task, 60 |Δθ| / T³ (``limits.jerk_vs_345``), or by the robot
  config (none by default).

The ratings come from the robot config (``robot.limits``); :class:`LimitsSpec` (the root
config's ``limits:`` block) says which of them a search enforces, and adds jerk bounds.
:func:`check` is the feasibility check of a sampled motion, on a grid at least eight
times denser than the report grid: every result reports it, enforced or not. The wrist
carries no dynamics in this model (§2.3) and is not checked.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from jaxpallet._pytree import array_module, pytree_dataclass
from jaxpallet.model.dynamics import sampled_torques
from jaxpallet.model.geometry import RANGE_NAMES, Cell, CellArrays, clearances, range_angles
from jaxpallet.model.joints import Joints
from jaxpallet.model.robot import Robot
from jaxpallet.motion.polynomial import PEAK_JERK_345
from jaxpallet.motion.sampled import Motion
from jaxpallet.records import LIMITS, Feasibility, LimitCheck
from jaxpallet.spec import Choice, Flag, Maybe, Real, Reals, Whole, field, from_config, invalid

PEAK_LIMITS = ("speed", "motor_torque", "reducer_torque", "jerk")
"""Limits on a peak over the motion, checked sample by sample (``rms_torque`` is the other
of :data:`~jaxpallet.records.LIMITS`)."""
UNITS = {"speed": "rad/s", "motor_torque": "N m", "rms_torque": "N m", "reducer_torque": "N m", "jerk": "rad/s^3"}
"""The unit of each limit's peak and bound (speeds and torques of the motor are motor side)."""
JERK_FLOOR = 1e-6
"""rad/s³: the smallest jerk bound (a joint that does not move has a 3-4-5 jerk of 0)."""


@dataclasses.dataclass(frozen=True)
class LimitsSpec:
    """Which limits a search enforces (the root config's ``limits:`` block).

    Attributes:
      speed: enforce the motors' maximum speed.
      torque: enforce the motors' peak torque and the reducers' allowable torque.
      rms: enforce the motors' rated (RMS) torque over the motion.
      jerk: a jerk bound, rad/s³: one number for every joint or [w, s, e]; None: none.
      jerk_vs_345: a jerk bound per joint as a ratio to the 3-4-5 law's own peak jerk on the
        same task; None: none. With both, and with the robot's own jerk rating (if it has
        one), the tightest holds.
      boundary_jerk: ``free``, or ``zero`` (zero jerk at both ends: two more linear
        constraints per joint in the Fourier family; the wrist then follows 4-5-6-7).
      tolerance: a motion is feasible when every checked peak is within (1 + tolerance) of
        its bound, on the dense grid; on a search's own grid, within (1 + tolerance / 10).
      margin: a search aims this far (relative) under each enforced bound (0: at the bound;
        a peak between the search's samples that breaks the tolerance is caught by the
        dense check, and the search tightens that bound and refines again).
      dense_factor: the feasibility grid is this many times denser than the report grid.
    """

    SETTING = "limits setting"

    speed: bool = field(True, rule=Flag())
    torque: bool = field(True, rule=Flag())
    rms: bool = field(True, rule=Flag())
    jerk: tuple[float, ...] | None = field(None, rule=Maybe(Reals(above=0.0)), unit="rad/s^3")
    jerk_vs_345: float | None = field(None, rule=Maybe(Real(above=0.0)))
    boundary_jerk: str = field("free", rule=Choice(("free", "zero")))
    tolerance: float = field(1e-3, rule=Real(min=0.0, max=0.1))
    margin: float = field(0.0, rule=Real(min=0.0, max=0.1))
    dense_factor: int = field(8, rule=Whole(min=8))

    def check(self, prefix: str) -> None:
        """Rules between fields (``spec.from_config`` calls this last)."""
        if self.jerk is not None and len(self.jerk) not in (1, 3):
            raise invalid(prefix, self, "jerk", "must be one number or 3 (waist, shoulder, elbow)")

    @property
    def zero_jerk(self) -> bool:
        return self.boundary_jerk == "zero"

    @property
    def wrist_law(self) -> str:
        """The wrist's polynomial law: 4-5-6-7 (zero jerk at both ends, like the Fourier
        joints then) with zero boundary jerk, else 3-4-5."""
        return "poly4567" if self.zero_jerk else "poly345"

    @property
    def grid_slack(self) -> float:
        """The excess over a bound that a search still counts as within it, on its own grid."""
        return 0.1 * self.tolerance

    @property
    def jerk_bounded(self) -> bool:
        return self.jerk is not None or self.jerk_vs_345 is not None

    def enforced(self, limit: str) -> bool:
        """Whether a search enforces ``limit`` (a jerk bound is enforced when one is set here;
        the robot's own jerk rating, if finite, always is)."""
        return {
            "speed": self.speed,
            "motor_torque": self.torque,
            "reducer_torque": self.torque,
            "rms_torque": self.rms,
            "jerk": self.jerk_bounded,
        }[limit]


DEFAULT = LimitsSpec()
"""The defaults: the robot's speed and torque limits enforced, no jerk bound."""
NONE = LimitsSpec(speed=False, torque=False, rms=False)
"""Nothing enforced (the paper's search): results are still checked."""


def limits_from_config(cfg: Any, prefix: str = "limits") -> LimitsSpec:
    """A :class:`LimitsSpec` from config; ``none`` (or ``off``) means :data:`NONE`,
    ``default`` :data:`DEFAULT` (the names of ``configs/limits/``)."""
    if cfg in ("none", "off", False):
        return NONE
    if cfg == "default":
        return DEFAULT
    return from_config(LimitsSpec, cfg, prefix)


@pytree_dataclass
class Bounds:
    """Bounds per limit and joint, (3,) each; +inf where a limit is not in force.

    speed: joint side, rad/s (the motor's maximum speed / n); motor_torque, rms_torque:
    motor side, N·m; reducer_torque: joint side, N·m; jerk: joint side, rad/s³.
    """

    speed: jax.Array
    motor_torque: jax.Array
    rms_torque: jax.Array
    reducer_torque: jax.Array
    jerk: jax.Array

    def scaled(self, factor: float | jax.Array) -> Bounds:
        """Every bound times ``factor`` (e.g. 1 − margin, the search's target)."""
        return jax.tree_util.tree_map(lambda b: b * factor, self)

    def active(self) -> tuple[str, ...]:
        """The limits with a finite bound for some joint (host-side: concrete bounds only)."""
        return tuple(k for k in LIMITS if np.any(np.isfinite(np.asarray(getattr(self, k)))))


def peak_jerk_345(q0: jax.Array, qf: jax.Array, duration: jax.Array | float) -> jax.Array:
    """The 3-4-5 law's peak |jerk| per joint, 60 |Δθ| / T³ (at both ends), rad/s³."""
    return PEAK_JERK_345 * jnp.abs(jnp.asarray(qf) - jnp.asarray(q0)) / jnp.asarray(duration) ** 3


def bounds(robot: Robot, spec: LimitsSpec, q0: jax.Array, qf: jax.Array, duration: float, *, enforced: bool) -> Bounds:
    """The bounds of a task under ``spec``: all the robot's ratings and the jerk bounds
    (``enforced=False``: what a result is checked against), or only those the spec
    enforces (``enforced=True``: what a search must respect). q0, qf: (≥ 3,) joint angles."""
    xp = array_module(robot.limits, robot.drive.gear_ratio, q0, qf, duration)
    lim = jax.tree_util.tree_map(xp.asarray, robot.limits)
    n = xp.asarray(robot.drive.gear_ratio)
    inf = xp.full((3,), xp.inf)
    jerk = lim.jerk
    if spec.jerk is not None:
        jerk = xp.minimum(jerk, xp.broadcast_to(xp.asarray(spec.jerk, dtype=float), (3,)))
    if spec.jerk_vs_345 is not None:
        ref = PEAK_JERK_345 * xp.abs(xp.asarray(qf)[:3] - xp.asarray(q0)[:3]) / xp.asarray(duration) ** 3
        jerk = xp.minimum(jerk, xp.maximum(spec.jerk_vs_345 * ref, JERK_FLOOR))
    out = Bounds(
        speed=lim.motor_max_speed / n,
        motor_torque=lim.motor_peak_torque,
        rms_torque=lim.motor_rated_torque,
        reducer_torque=lim.reducer_peak_torque,
        jerk=xp.broadcast_to(jerk, (3,)),
    )
    if enforced:  # the robot's own jerk rating (if any) holds whatever the spec says
        out = Bounds(**{k: getattr(out, k) if spec.enforced(k) or k == "jerk" else inf for k in LIMITS})
    return out


def sample_ratios(robot: Robot, b: Bounds, qd: Joints, tau: Joints, jerk: Joints) -> tuple[Joints, ...]:
    """Peak-limit ratios, |value| / bound (0 where the bound is +inf), one Joints per limit
    in the order of :data:`PEAK_LIMITS`: qd, jerk joint side; tau the joint-side driving
    torque, N·m (Joints of any one shape: samples, or scalars)."""
    n = robot.drive.gear_ratio
    values = {
        "speed": tuple(jnp.abs(w) for w in qd),
        "motor_torque": tuple(jnp.abs(t) * (1.0 / n[j]) for j, t in enumerate(tau)),
        "reducer_torque": tuple(jnp.abs(t) for t in tau),
        "jerk": tuple(jnp.abs(x) for x in jerk),
    }
    return tuple(tuple(v * (1.0 / getattr(b, k)[j]) for j, v in enumerate(values[k])) for k in PEAK_LIMITS)


def peaks_of(
    robot: Robot, qd: jax.Array, tau: jax.Array, jerk: jax.Array, rms_weights: jax.Array, duration: jax.Array, mask: jax.Array | None = None
) -> dict[str, jax.Array]:
    """The peak of each limited quantity over a sampled motion, (3,) each, from its joint
    speeds, driving torques (joint side, N·m) and jerks, (K, 3) each: motor speed (rad/s),
    motor torque, RMS motor torque (N·m, motor side: √(Σ w τ_motor² / T) with the
    quadrature weights ``rms_weights`` (K,), e.g. the trapezoid rule's), reducer torque
    (N·m, joint side), jerk (rad/s³). ``mask`` (K,): the samples the peaks are taken over
    (None: all)."""
    n = robot.drive.gear_ratio
    tau_motor = tau / n[None, :]
    peak = lambda x: jnp.max(jnp.abs(x) if mask is None else jnp.where(mask[:, None], jnp.abs(x), 0.0), axis=0)
    mean_square = jnp.sum(rms_weights[:, None] * tau_motor**2, axis=0) / duration
    return {
        "speed": peak(qd) * n,
        "motor_torque": peak(tau_motor),
        "rms_torque": jnp.sqrt(mean_square),
        "reducer_torque": peak(tau),
        "jerk": peak(jerk),
    }


def motion_peaks(robot: Robot, t: jax.Array, m: Motion, payload: jax.Array | float = 0.0) -> dict[str, jax.Array]:
    """:func:`peaks_of` a sampled motion (its torques by the model): ``t`` (K,) increasing
    times of the samples."""
    q, qd, qdd, jerk = (x[:, :3] for x in (m.q, m.qd, m.qdd, m.jerk))
    tau = sampled_torques(robot, q, qd, qdd, payload)
    return {**peaks_of(robot, qd, tau, jerk, trapezoid_weights(t), t[-1] - t[0]), **range_peaks(m.q)}


def trapezoid_weights(t: jax.Array) -> jax.Array:
    """The trapezoid rule's weights (K,) at increasing times ``t`` (K,)."""
    dt = jnp.diff(t)
    zero = jnp.zeros((1,), t.dtype)
    return 0.5 * (jnp.concatenate([dt, zero]) + jnp.concatenate([zero, dt]))


motion_peaks_jit = jax.jit(motion_peaks)


def range_peaks(q: jax.Array) -> dict[str, jax.Array]:
    """The lowest and highest value (5,) each of the ranged angles (θ1, θ2, θ3, θ3 − θ2,
    θ4) over a sampled motion, q (K, 4)."""
    x = jnp.stack(range_angles(tuple(q[:, j] for j in range(4))), axis=-1)
    return {"range_low": jnp.min(x, axis=0), "range_high": jnp.max(x, axis=0)}


def clearance_peaks(cell: CellArrays, q: jax.Array, tool: jax.Array) -> dict[str, jax.Array]:
    """The least clearance (K + 1,) of the carried box to each obstacle (and the floor)
    over a sampled motion, m, exact (:func:`~jaxpallet.model.geometry.box_distance`): q (K', 4)
    joint angles, tool (K', 3) the tool point."""
    yaw = q[:, 0] + q[:, 3]
    each = jax.vmap(lambda p, y: clearances(cell, (p[0], p[1], p[2]), y, exact=True))(tool, yaw)
    return {"clearance": jnp.min(each, axis=0)}


def _range_check(robot: Robot, peaks: dict[str, Any]) -> LimitCheck:
    """The joints' ranges: per ranged angle, its value nearest an end (rad), that end, and
    ratio 1 + excess / half the span (0 at the range's middle, 1 at its end)."""
    low, high = np.asarray(peaks["range_low"], dtype=float), np.asarray(peaks["range_high"], dtype=float)
    lo, hi = np.asarray(robot.ranges.low), np.asarray(robot.ranges.high)
    under, over = lo - low, high - hi
    nearer_high = over >= under
    excess = np.maximum(under, over)
    return LimitCheck(
        peak=tuple(np.where(nearer_high, high, low).tolist()),
        bound=tuple(np.where(nearer_high, hi, lo).tolist()),
        ratio=tuple(np.maximum(0.0, 1.0 + excess / (0.5 * (hi - lo))).tolist()),
        unit="rad",
        enforced=True,
        labels=RANGE_NAMES,
    )


def _clearance_check(cell: Cell, peaks: dict[str, Any]) -> LimitCheck:
    """The clearance: the least distance to any obstacle (m), the closest one named, the
    margin, and ratio max(0, 2 − clearance / margin) (1 at the margin, 2 touching, 0 at
    twice the margin or more)."""
    each = np.asarray(peaks["clearance"], dtype=float)
    i = int(np.argmin(each))
    c, m = float(each[i]), max(float(cell.margin), 1e-6)
    ratio = max(0.0, 2.0 - c / m)
    return LimitCheck(peak=(c,), bound=(float(cell.margin),), ratio=(ratio,), unit="m", enforced=cell.enforce, labels=(cell.names()[i],))


def check_peaks(
    robot: Robot,
    spec: LimitsSpec,
    q0: jax.Array,
    qf: jax.Array,
    duration: float,
    peaks: dict[str, Any],
    grid: int,
    cell: Cell | None = None,
) -> Feasibility:
    """The :class:`~jaxpallet.records.Feasibility` of a motion from its peaks
    (:func:`motion_peaks`, taken on a dense grid of ``grid`` samples): per limit the peak,
    the bound and their ratio per joint, and whether the spec enforces it; the joints'
    ranges where the peaks have them (:func:`range_peaks`), and with a ``cell`` the
    clearance (:func:`clearance_peaks`). The speed is reported on the motor shaft."""
    b = bounds(robot, spec, q0, qf, duration, enforced=False)
    in_force = bounds(robot, spec, q0, qf, duration, enforced=True).active()
    n = np.asarray(robot.drive.gear_ratio)
    checks = {}
    for k in LIMITS:
        peak = np.asarray(peaks[k], dtype=float)
        bound = np.asarray(getattr(b, k)) * (n if k == "speed" else 1.0)
        ratio = np.where(np.isfinite(bound), peak / bound, 0.0)
        checks[k] = LimitCheck(
            peak=tuple(peak.tolist()),
            bound=tuple(float(x) if np.isfinite(x) else None for x in bound),
            ratio=tuple(ratio.tolist()),
            unit=UNITS[k],
            enforced=k in in_force,
        )
    if "range_low" in peaks:
        checks["joint_range"] = _range_check(robot, peaks)
    if cell is not None and "clearance" in peaks:
        checks["clearance"] = _clearance_check(cell, peaks)
    ref = PEAK_JERK_345 * np.abs(np.asarray(qf)[:3] - np.asarray(q0)[:3]) / float(duration) ** 3
    jerk = np.asarray(peaks["jerk"], dtype=float)
    return Feasibility(
        limits=checks,
        tolerance=float(spec.tolerance),
        grid=int(grid),
        jerk_vs_345=tuple(float(p / r) if r > 0 else None for p, r in zip(jerk, ref, strict=True)),
        spec=dataclasses.asdict(spec),
    )


def check(
    robot: Robot,
    spec: LimitsSpec,
    q0: jax.Array,
    qf: jax.Array,
    duration: float,
    t: jax.Array,
    m: Motion,
    payload: jax.Array | float = 0.0,
) -> Feasibility:
    """The feasibility of a motion sampled densely at times ``t`` (endpoints included):
    :func:`check_peaks` of its :func:`motion_peaks`."""
    peaks = motion_peaks_jit(robot, jnp.asarray(t), m, payload)
    return check_peaks(robot, spec, q0, qf, duration, jax.device_get(peaks), int(np.shape(t)[0]))


def dense_times(duration: float, report_samples: int, spec: LimitsSpec) -> np.ndarray:
    """The feasibility grid: ``dense_factor`` x the report grid, both endpoints included."""
    return np.linspace(0.0, float(duration), spec.dense_factor * int(report_samples) + 1)
