"""The cell's geometry (docs/reference/model.md §11): the joints' ranges, obstacles as boxes, the floor,
what the tool carries, and the clearance between them along a motion.

**Joint ranges** (:class:`JointRanges`, the robot's, ``ranges:`` of its config): θ1, θ2,
θ3, the parallelogram's relative angle θ3 − θ2, and θ4, each between two angles (rad). A
task whose start or end pose lies outside them is a one-line error (:func:`check_ranges`);
along a motion they are limits like the others (:func:`range_excess`).

**Obstacles** are boxes in the base frame (:class:`Box`: centre, size along their own x,
y, z, yaw about z). What the tool carries is a box too: the case (its size from the
pallet), hanging under the tool point (the tool holds the middle of its top face) and
turned with the tool's yaw Φ = θ1 + θ4, or the empty gripper. A :class:`Cell` is the
obstacles a move must clear, the box the tool carries, the floor and the margin; as
arrays (:class:`CellArrays`, padded to a capacity so that moves with different obstacles
share one compiled program) it enters a search's problem.

**Clearance.** Every box here turns about z only, so two of them are prisms over
rectangles, and their Minkowski difference is a prism over an octagon: the signed distance
between two boxes (:func:`box_distance`, negative: the depth of overlap) is exact from the
rectangles' distance in the plane and the gap in height. Searches use the separating-axis
value instead (:func:`box_separation`: the largest gap along z and the four edge normals;
the exact depth of overlap when they overlap, a lower bound of the distance when they do
not, exact when a face separates them, as a case carried over a stack is), which is
smooth enough for the augmented Lagrangian and cheap: a motion whose separation keeps the
margin has at least that clearance.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Sequence

import jax
import jax.numpy as jnp
import numpy as np

from jaxpallet._pytree import pytree_dataclass
from jaxpallet.errors import UnreachablePoseError
from jaxpallet.spec import Array, Flag, Maybe, Real, Text, field, invalid

RANGE_NAMES = ("θ1", "θ2", "θ3", "θ3 − θ2", "θ4")
"""The ranged angles, in the order of :class:`JointRanges`."""

CLEARANCE_UNIT = 0.1
"""m: a search's clearance constraints are (margin − separation) / this (1 cm = 0.1)."""
FAR = 1e9
"""m: the distance to an inactive obstacle (a padding box) and the height of a missing floor:
farther than anything the robot reaches, so that neither ever binds."""
PADDING_BOX = (0.0, 0.0, -1e3, 1e-3, 1e-3, 1e-3, 0.0)
"""The row of an inactive box (centre x, y, z; half-sizes; yaw): tiny, a kilometre below
the floor, and masked by ``active``."""


@dataclasses.dataclass(frozen=True)
class JointRanges:
    """The joints' ranges, rad, in the order of :data:`RANGE_NAMES` (docs/reference/model.md §11:
    θ1 ∈ [−180°, 180°], θ2 ∈ [15°, 140°], θ3 ∈ [75°, 235°], θ3 − θ2 ∈ [20°, 165°],
    θ4 ∈ [−360°, 360°]; assumed). Hashable: a static part of the robot."""

    low: tuple[float, ...] = tuple(math.radians(d) for d in (-180.0, 15.0, 75.0, 20.0, -360.0))
    high: tuple[float, ...] = tuple(math.radians(d) for d in (180.0, 140.0, 235.0, 165.0, 360.0))

    def angles(self, q: np.ndarray) -> np.ndarray:
        """The ranged angles (..., 5) of joint angles q (..., 4)."""
        q = np.asarray(q, dtype=float)
        return np.stack([q[..., 0], q[..., 1], q[..., 2], q[..., 2] - q[..., 1], q[..., 3]], axis=-1)


def range_angles(q: Sequence[jax.Array]) -> tuple[jax.Array, ...]:
    """The ranged angles of (θ1, θ2, θ3, θ4) (any shapes, traceable), as a tuple of 5."""
    t1, t2, t3, t4 = q
    return (t1, t2, t3, t3 - t2, t4)


def range_excess(ranges: JointRanges, q: Sequence[jax.Array]) -> tuple[jax.Array, ...]:
    """How far each ranged angle of (θ1, θ2, θ3, θ4) is past its range, rad (negative:
    inside, by that much from the nearer end): max(low − x, x − high), per angle."""
    return tuple(jnp.maximum(lo - x, x - hi) for x, lo, hi in zip(range_angles(q), ranges.low, ranges.high, strict=True))


def check_ranges(ranges: JointRanges, q: np.ndarray, pose: np.ndarray, what: str) -> None:
    """Raise a one-line :class:`~jaxpallet.errors.UnreachablePoseError` naming the pose
    when the joint angles q (4,) of a task's end lie outside the ranges."""
    x = ranges.angles(q)
    for name, value, lo, hi in zip(RANGE_NAMES, x, ranges.low, ranges.high, strict=True):
        if not lo - 1e-9 <= value <= hi + 1e-9:
            shown = ", ".join(f"{v:.4g}" for v in np.asarray(pose, dtype=float))
            raise UnreachablePoseError(
                f"{what} pose (X, Y, Z, Φ) = ({shown}) needs {name} = {math.degrees(value):.1f}°, "
                f"outside its range [{math.degrees(lo):.0f}°, {math.degrees(hi):.0f}°]"
            )


# ----------------------------------------------------------------------------- boxes


@dataclasses.dataclass(frozen=True)
class Box:
    """An obstacle: a box in the base frame.

    Attributes:
      centre: (x, y, z), m; size: its lengths along its own x, y, z, m; yaw: its turn
      about z, rad; name: what reports call it (``case L2-C5``, ``conveyor``)."""

    centre: tuple[float, ...]
    size: tuple[float, ...]
    yaw: float = 0.0
    name: str = "box"

    @classmethod
    def standing(cls, footprint_centre: Sequence[float], size: Sequence[float], top: float, yaw: float = 0.0, name: str = "box") -> Box:
        """A box of ``size`` whose top face is at height ``top``, centred over (x, y)."""
        x, y = (float(v) for v in footprint_centre[:2])
        return cls((x, y, float(top) - 0.5 * float(size[2])), tuple(float(s) for s in size), float(yaw), name)

    @property
    def row(self) -> np.ndarray:
        """(7,) centre, half sizes, yaw: the box as :class:`CellArrays` holds it."""
        return np.array([*self.centre, *(0.5 * np.asarray(self.size, dtype=float)), self.yaw], dtype=float)

    def corners(self) -> np.ndarray:
        """(8, 3) its corners (for figures)."""
        h = 0.5 * np.asarray(self.size, dtype=float)
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        signs = np.array([[i, j, k] for k in (-1, 1) for j in (-1, 1) for i in (-1, 1)], dtype=float)
        local = signs * h
        return np.column_stack([c * local[:, 0] - s * local[:, 1], s * local[:, 0] + c * local[:, 1], local[:, 2]]) + np.asarray(
            self.centre
        )


GRIPPER = (0.3, 0.3, 0.15)
"""m: the empty gripper's box under the tool point (docs/reference/model.md §11, assumed)."""


@dataclasses.dataclass(frozen=True)
class CellSpec:
    """The cell's settings (the root config's ``cell:`` block; docs/reference/model.md §11, assumed).

    Attributes:
      margin: the clearance every motion keeps from every obstacle and the floor, m.
      floor: the floor's height, m (null: no floor).
      gripper: (length, width, height) of the empty gripper's box under the tool, m.
      conveyor: (length along X, width along Y) of the pick conveyor, m (its top is the
        pick pose's z less the case height; the case stands on it); null: none.
      boxes: more obstacles: a list of [x, y, z, length, width, height, yaw_deg] (centre
        and size, m; yaw about z, degrees), or null.
      enforce: searches keep the clearance (false: it is only checked).
    """

    SETTING = "cell setting"

    margin: float = field(0.05, rule=Real(min=0.0, max=1.0), unit="m")
    floor: float | None = field(0.0, rule=Maybe(Real(min=-10.0, max=10.0)), unit="m")
    gripper: tuple[float, ...] = field(GRIPPER, rule=Array(shape=(3,), sign="positive", what="(length, width, height)"), unit="m")
    conveyor: tuple[float, ...] | None = field((2.0, 0.6), rule=Maybe(Array(shape=(2,), sign="positive", what="(length, width)")), unit="m")
    boxes: tuple | None = field(None, rule=Maybe(Array(what="a list of [x, y, z, length, width, height, yaw_deg] rows")))
    enforce: bool = field(True, rule=Flag())
    name: str = field("cell", rule=Text())

    def check(self, prefix: str) -> None:
        """Rules between fields (``spec.from_config`` calls this last)."""
        if self.boxes is not None and (np.ndim(self.boxes) != 2 or np.shape(self.boxes)[1] != 7):
            raise invalid(prefix, self, "boxes", "must be a list of [x, y, z, length, width, height, yaw_deg] rows")
        if self.boxes is not None and np.any(np.asarray(self.boxes, dtype=float)[:, 3:6] <= 0.0):
            raise invalid(prefix, self, "boxes", "needs sizes (length, width, height) above 0")

    def user_boxes(self) -> list[Box]:
        """The ``boxes`` as :class:`Box` es."""
        if self.boxes is None:
            return []
        rows = np.asarray(self.boxes, dtype=float).reshape(-1, 7)
        return [Box(tuple(r[:3]), tuple(r[3:6]), math.radians(r[6]), f"box {i + 1}") for i, r in enumerate(rows)]


@dataclasses.dataclass(frozen=True)
class Cell:
    """What one move must clear: obstacles, the box the tool carries, the floor, margin.

    Attributes:
      obstacles: the boxes.
      carried: (length, width, height) of the box under the tool point, m (the case, or
        the empty gripper); it turns with the tool's yaw.
      margin: the clearance to keep, m; floor: the floor's height (None: none), m.
      enforce: searches keep the clearance (else it is only checked).
      capacity: the obstacles a search's arrays hold (None: the next multiple of 8): cells
        of one capacity share compiled programs (a pallet's transfers, a planner's moves).
    """

    obstacles: tuple[Box, ...]
    carried: tuple[float, ...] = GRIPPER
    margin: float = 0.05
    floor: float | None = 0.0
    enforce: bool = True
    capacity: int | None = None

    def with_obstacles(self, obstacles: Sequence[Box]) -> Cell:
        return dataclasses.replace(self, obstacles=tuple(obstacles))

    def names(self) -> tuple[str, ...]:
        """What reports call each obstacle, then the floor."""
        return (*(b.name for b in self.obstacles), "floor")

    def arrays(self, capacity: int | None = None) -> CellArrays:
        """The cell as arrays, its obstacles padded to ``capacity`` (None: its own, else the
        next multiple of 8) with inactive boxes."""
        n = len(self.obstacles)
        cap = capacity or self.capacity or 8 * max(1, -(-n // 8))
        if n > cap:
            raise ValueError(f"a cell of {n} obstacles does not fit a capacity of {cap}")
        rows = np.tile(np.asarray(PADDING_BOX), (cap, 1))
        if n:
            rows[:n] = np.stack([b.row for b in self.obstacles])
        active = (np.arange(cap) < n).astype(float)
        floor = -FAR if self.floor is None else float(self.floor)
        carried = 0.5 * np.asarray(self.carried, dtype=float)
        return CellArrays(boxes=rows, active=active, carried=carried, margin=np.asarray(float(self.margin)), floor=np.asarray(floor))


@pytree_dataclass
class CellArrays:
    """A :class:`Cell` as a search's problem holds it: boxes (K, 7) (centre, half sizes,
    yaw), active (K,) 1 for a real obstacle, carried (3,) the carried box's half sizes,
    margin () m, floor () m (−1e9: none)."""

    boxes: jax.Array
    active: jax.Array
    carried: jax.Array
    margin: jax.Array
    floor: jax.Array


# ----------------------------------------------------------------------------- distances


def _axes(yaw: jax.Array) -> tuple[tuple[jax.Array, jax.Array], tuple[jax.Array, jax.Array]]:
    c, s = jnp.cos(yaw), jnp.sin(yaw)
    return (c, s), (-s, c)


def _extent(half: jax.Array, axes, u) -> jax.Array:
    """Half the length of a rectangle (half sizes ``half[:2]``, own axes ``axes``) along u."""
    (a1, a2) = axes
    return half[0] * jnp.abs(a1[0] * u[0] + a1[1] * u[1]) + half[1] * jnp.abs(a2[0] * u[0] + a2[1] * u[1])


def _plane_gaps(a: jax.Array, b: jax.Array) -> jax.Array:
    """The gaps (4,) between two rectangles (rows of 7) along their four edge normals."""
    axes_a, axes_b = _axes(a[6]), _axes(b[6])
    d = (b[0] - a[0], b[1] - a[1])
    gaps = []
    for u in (*axes_a, *axes_b):
        gaps.append(jnp.abs(d[0] * u[0] + d[1] * u[1]) - _extent(a[3:5], axes_a, u) - _extent(b[3:5], axes_b, u))
    return jnp.stack(gaps)


def box_separation(a: jax.Array, b: jax.Array) -> jax.Array:
    """The separating-axis value of two boxes (rows of 7: centre, half sizes, yaw about
    z), m: the largest gap along z and the four edge normals in the plane. Positive: they
    are apart by at least this (exactly this when a face separates them); negative: they
    overlap, by this depth."""
    gap_z = jnp.abs(b[2] - a[2]) - a[5] - b[5]
    return jnp.maximum(gap_z, jnp.max(_plane_gaps(a, b)))


def _point_to_rectangle(p: tuple[jax.Array, jax.Array], r: jax.Array) -> jax.Array:
    """The distance from a point of the plane to a rectangle (row of 7), 0 inside."""
    (a1, a2) = _axes(r[6])
    dx, dy = p[0] - r[0], p[1] - r[1]
    u, v = dx * a1[0] + dy * a1[1], dx * a2[0] + dy * a2[1]
    return jnp.hypot(jnp.maximum(jnp.abs(u) - r[3], 0.0), jnp.maximum(jnp.abs(v) - r[4], 0.0))


def _corners2(r: jax.Array) -> list[tuple[jax.Array, jax.Array]]:
    (a1, a2) = _axes(r[6])
    return [(r[0] + i * r[3] * a1[0] + j * r[4] * a2[0], r[1] + i * r[3] * a1[1] + j * r[4] * a2[1]) for i in (-1, 1) for j in (-1, 1)]


def box_distance(a: jax.Array, b: jax.Array) -> jax.Array:
    """The signed distance between two boxes (rows of 7), m: their distance when apart,
    minus the depth of their overlap when they overlap (exact for boxes turned about z)."""
    gap_z = jnp.abs(b[2] - a[2]) - a[5] - b[5]
    plane_gap = jnp.max(_plane_gaps(a, b))
    plane = jnp.min(jnp.stack([_point_to_rectangle(c, b) for c in _corners2(a)] + [_point_to_rectangle(c, a) for c in _corners2(b)]))
    plane = jnp.where(plane_gap > 0.0, plane, 0.0)  # rectangles that overlap are 0 apart in the plane
    apart = (gap_z > 0.0) | (plane_gap > 0.0)
    return jnp.where(apart, jnp.hypot(jnp.maximum(gap_z, 0.0), plane), jnp.maximum(gap_z, plane_gap))


def carried_box(cell: CellArrays, tool: Sequence[jax.Array], yaw: jax.Array) -> jax.Array:
    """The carried box (row of 7) when the tool point is at (X, Y, Z) with yaw Φ: it hangs
    under the tool point, the tool at the middle of its top face."""
    h = cell.carried
    return jnp.stack([tool[0], tool[1], tool[2] - h[2], h[0], h[1], h[2], yaw])


def separations(boxes: jax.Array, box: jax.Array) -> jax.Array:
    """:func:`box_separation` of one box (row of 7) against many (K, 7), (K,), vectorised:
    the gaps along the four edge normals need only the boxes' own cosines and sines and
    |cos|, |sin| of their relative yaw, no trigonometry per pair."""
    cb, sb = jnp.cos(boxes[:, 6]), jnp.sin(boxes[:, 6])  # the obstacles' axes (sample-independent)
    ca, sa = jnp.cos(box[6]), jnp.sin(box[6])
    c = jnp.abs(ca * cb + sa * sb)  # |cos(yaw_a − yaw_b)|
    s = jnp.abs(sa * cb - ca * sb)  # |sin(yaw_a − yaw_b)|
    dx, dy = boxes[:, 0] - box[0], boxes[:, 1] - box[1]
    ha, hb = box[3:6], boxes[:, 3:6]
    gaps = (
        jnp.abs(dx * ca + dy * sa) - ha[0] - hb[:, 0] * c - hb[:, 1] * s,  # along a's x
        jnp.abs(-dx * sa + dy * ca) - ha[1] - hb[:, 0] * s - hb[:, 1] * c,  # along a's y
        jnp.abs(dx * cb + dy * sb) - hb[:, 0] - ha[0] * c - ha[1] * s,  # along b's x
        jnp.abs(-dx * sb + dy * cb) - hb[:, 1] - ha[0] * s - ha[1] * c,  # along b's y
        jnp.abs(boxes[:, 2] - box[2]) - ha[2] - hb[:, 2],  # along z
    )
    return functools.reduce(jnp.maximum, gaps)


def clearances(cell: CellArrays, tool: Sequence[jax.Array], yaw: jax.Array, exact: bool = False) -> jax.Array:
    """The carried box's clearance to every obstacle and to the floor, (K + 1,), m, at one
    sample (inactive obstacles: +1e9); ``exact``: signed distances (:func:`box_distance`),
    else separating-axis values (:func:`separations`, a search's)."""
    box = carried_box(cell, tool, yaw)
    to_boxes = jax.vmap(lambda b: box_distance(box, b))(cell.boxes) if exact else separations(cell.boxes, box)
    to_boxes = jnp.where(cell.active > 0.5, to_boxes, FAR)
    return jnp.concatenate([to_boxes, (box[2] - box[5] - cell.floor)[None]])


def nearest_clearance(cell: CellArrays, tool: Sequence[jax.Array], yaw: jax.Array) -> jax.Array:
    """The least of :func:`clearances` (separating-axis values) at one sample, m, with the
    gradient of the nearest obstacle's (or the floor's) alone: the same value, found among
    all K + 1 without a gradient, then that one measured again with it. Where two are
    equally near the gradient is one of theirs (the minimum's subgradient) rather than
    their mean. A pallet move's fresh continuation (300 cells, 16 boxes) then costs 0.66 ms
    an evaluation against 0.79 ms with the minimum's gradient through every obstacle
    (experiments/results/clearance_gradient.txt)."""
    every = clearances(cell, [jax.lax.stop_gradient(t) for t in tool], jax.lax.stop_gradient(yaw))
    i = jnp.argmin(every)
    k = jnp.minimum(i, every.shape[0] - 2)  # (the floor is the last)
    box = carried_box(cell, tool, yaw)
    to_box = jnp.where(jnp.asarray(cell.active)[k] > 0.5, separations(jnp.asarray(cell.boxes)[k][None], box)[0], FAR)
    return jnp.where(i == every.shape[0] - 1, box[2] - box[5] - cell.floor, to_box)


__all__ = [
    "CLEARANCE_UNIT",
    "GRIPPER",
    "RANGE_NAMES",
    "Box",
    "Cell",
    "CellArrays",
    "CellSpec",
    "JointRanges",
    "box_distance",
    "box_separation",
    "carried_box",
    "check_ranges",
    "clearances",
    "nearest_clearance",
    "range_angles",
    "range_excess",
    "separations",
]
