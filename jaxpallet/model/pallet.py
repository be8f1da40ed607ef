"""A pallet pattern and the moves that build it (docs/reference/model.md §10).

A :class:`PalletSpec` (``configs/pallet/*.yaml``, the root config's ``pallet:`` block) says
where the pallet is, the size and mass of a case, how many layers, and where each case of a
layer goes: a grid of rows × columns, or an explicit list of (x, y, yaw) in the pallet's
frame; alternate layers may be turned about the pallet's vertical axis. It expands
(:func:`placements`) to one place pose per case, bottom layer first, and each case to one
cycle (:class:`CycleSpec`, :mod:`jaxpallet.model.cycle`):

    lift at the pick point (loaded)  → loaded transfer  → lower at the place point,
    release, lift at the place point → return transfer  → lower at the pick point.

The two transfers (rest to rest between the approach points, ``approach`` above the pick
and place points) are the moves a planner optimises (:func:`transfers`); the loaded one
carries the case's mass at the tool point, the return carries nothing.

Frames: the pallet frame has its origin at the centre of the pallet's top surface, x along
the pallet's length turned by ``yaw`` from the robot's X axis. A case's pose is the tool
point at the middle of its top face, its yaw the tool's.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import jax.numpy as jnp
import numpy as np

from jaxpallet.errors import ConfigError, UnreachablePoseError
from jaxpallet.model.geometry import Box, Cell, CellSpec
from jaxpallet.model.kinematics import check_reachable
from jaxpallet.model.robot import Robot
from jaxpallet.model.task import RATED_PAYLOAD, Task
from jaxpallet.spec import Array, Choice, Flag, Maybe, Nested, Real, Text, Whole, field, invalid

LEGS = ("loaded", "return")
"""The two transfers of a cycle, in order."""


@dataclasses.dataclass(frozen=True)
class CycleSpec:
    """One pick-and-place cycle's geometry and timing (the ``pallet.cycle`` block).

    Attributes:
      approach: height of the approach points above the pick and place points, m.
      lift, lower: durations of the vertical segments, s.
      transfer: duration T of each transfer (loaded and return), s.
      vertical_law: the time scaling of the vertical segments (``poly345`` or ``poly4567``).
    """

    SETTING = "cycle setting"

    approach: float = field(0.30, rule=Real(above=0.0, max=1.0), unit="m")
    lift: float = field(0.6, rule=Real(above=0.0, max=60.0), unit="s")
    lower: float = field(0.6, rule=Real(above=0.0, max=60.0), unit="s")
    transfer: float = field(3.0, rule=Real(above=0.0, max=60.0), unit="s")
    vertical_law: str = field("poly345", rule=Choice(("poly345", "poly4567")))


@dataclasses.dataclass(frozen=True)
class PalletSpec:
    """A pallet pattern (the root config's ``pallet:`` block).

    Attributes:
      name: the pattern's name.
      origin: (x, y, z) of the centre of the pallet's top surface in the robot's base frame, m.
      yaw: the pallet's yaw in the base frame, degrees.
      case: (length, width, height) of a case, m (length along the case's own x).
      case_mass: kg, at most the rated payload (120 kg).
      layers: the number of layers.
      rows, columns: the grid of a layer: ``columns`` along the pallet's x, ``rows`` along
        its y, each cell the case's footprint turned by ``case_yaw`` (used when ``cases``
        is null).
      case_yaw: the yaw of every case of the grid in the pallet frame, degrees (0 or 90
        for a tight grid).
      cases: an explicit layer: a list of [x, y, yaw] (m, m, degrees) in the pallet
        frame; null: the grid.
      alternate_yaw: every second layer (the 2nd, 4th, ...) is the first one turned by this
        angle about the pallet's vertical axis, degrees (0: all layers alike).
      pick: the pick pose (X, Y, Z, Φ) of the tool on a case's top face, m and rad.
      skip_unreachable: list and skip cases whose place or approach pose is out of reach
        (false: that is an error naming the layer, case and pose).
      retime: ``none`` (every transfer takes ``cycle.transfer``) or
        ``energy_per_cycle_time``: durations per move that minimise the pallet's transfer
        energy with the same total transfer time (or ``cycle_time``), see
        :mod:`jaxpallet.cell.pallet`.
      transfer_time: the pallet's total transfer time for ``retime``, s (null: the number
        of transfers × ``cycle.transfer``).
      cycle: the cycle's geometry and timing (:class:`CycleSpec`).
      board: (length along the pallet's x, width) of the pallet's board, m: a box from the
        floor to the pallet's top (``origin``'s z), an obstacle of every transfer.
    """

    SETTING = "pallet setting"

    name: str = field("pallet", rule=Text())
    origin: tuple[float, ...] = field((1.9, 0.0, 0.15), rule=Array(shape=(3,), what="a point (x, y, z) of 3 numbers"), unit="m")
    yaw: float = field(0.0, rule=Real(min=-360.0, max=360.0), unit="deg")
    case: tuple[float, ...] = field(
        (0.4, 0.3, 0.25), rule=Array(shape=(3,), sign="positive", what="(length, width, height) of 3 numbers"), unit="m"
    )
    case_mass: float = field(20.0, rule=Real(min=0.0, max=RATED_PAYLOAD), unit="kg")
    layers: int = field(5, rule=Whole(min=1, max=100))
    rows: int = field(2, rule=Whole(min=1, max=100))
    columns: int = field(4, rule=Whole(min=1, max=100))
    case_yaw: float = field(90.0, rule=Real(min=-360.0, max=360.0), unit="deg")
    cases: Any = field(None, rule=Maybe(Array()))
    alternate_yaw: float = field(180.0, rule=Real(min=-360.0, max=360.0), unit="deg")
    pick: tuple[float, ...] = field((0.0, 1.9, 0.8, 0.0), rule=Array(shape=(4,), what="a pose (X, Y, Z, Φ) of 4 numbers"))
    skip_unreachable: bool = field(False, rule=Flag())
    retime: str = field("none", rule=Choice(("none", "energy_per_cycle_time")))
    transfer_time: float | None = field(None, rule=Maybe(Real(above=0.0)), unit="s")
    cycle: CycleSpec = field(CycleSpec(), rule=Nested(CycleSpec))
    board: tuple[float, ...] = field(
        (1.2, 0.8), rule=Array(shape=(2,), sign="positive", what="(length, width) of 2 numbers"), unit="m", added="0.3.0"
    )

    def check(self, prefix: str) -> None:
        cases = None if self.cases is None else np.asarray(self.cases)
        if cases is not None and (cases.ndim != 2 or cases.shape[1] != 3 or cases.shape[0] == 0):
            raise invalid(prefix, self, "cases", "must be a list of [x, y, yaw] rows (m, m, degrees), or null for the grid")

    def layer_cases(self) -> np.ndarray:
        """The first layer's cases, (n, 3): x, y (m) and yaw (rad) in the pallet frame."""
        if self.cases is not None:
            c = np.asarray(self.cases, dtype=float).reshape(-1, 3)
            return np.column_stack([c[:, 0], c[:, 1], np.radians(c[:, 2])])
        yaw = math.radians(self.case_yaw)
        length, width = float(self.case[0]), float(self.case[1])
        pitch_x = abs(length * math.cos(yaw)) + abs(width * math.sin(yaw))  # the turned footprint
        pitch_y = abs(length * math.sin(yaw)) + abs(width * math.cos(yaw))
        xs = (np.arange(self.columns) - (self.columns - 1) / 2.0) * pitch_x
        ys = (np.arange(self.rows) - (self.rows - 1) / 2.0) * pitch_y
        grid = [(x, y, yaw) for y in ys for x in xs]  # row by row, along the pallet's x
        return np.asarray(grid, dtype=float)


@dataclasses.dataclass(frozen=True)
class Placement:
    """Where one case goes: layer and case numbers (from 1), its pose (X, Y, Z, Φ)."""

    layer: int
    case: int
    pose: np.ndarray

    @property
    def label(self) -> str:
        return f"layer {self.layer}, case {self.case}"


def placements(spec: PalletSpec) -> list[Placement]:
    """Every case's place pose, bottom layer first, in the base frame."""
    layer = spec.layer_cases()
    yaw0 = math.radians(spec.yaw)
    ox, oy, oz = (float(v) for v in spec.origin)
    height = float(spec.case[2])
    out = []
    for k in range(spec.layers):
        turn = math.radians(spec.alternate_yaw) if k % 2 else 0.0
        c, s = math.cos(turn), math.sin(turn)
        x = c * layer[:, 0] - s * layer[:, 1]
        y = s * layer[:, 0] + c * layer[:, 1]
        yaw = layer[:, 2] + turn
        cx, sx = math.cos(yaw0), math.sin(yaw0)
        for i in range(layer.shape[0]):
            X = ox + cx * x[i] - sx * y[i]
            Y = oy + sx * x[i] + cx * y[i]
            Z = oz + (k + 1) * height
            phi = math.remainder(yaw0 + yaw[i], 2.0 * math.pi)
            out.append(Placement(layer=k + 1, case=i + 1, pose=np.array([X, Y, Z, phi])))
    return out


def approach(pose: np.ndarray, height: float) -> np.ndarray:
    """The approach point ``height`` above a pose."""
    return np.asarray(pose, dtype=float) + np.array([0.0, 0.0, height, 0.0])


@dataclasses.dataclass(frozen=True)
class Transfer:
    """One optimised move of a pallet: a placement's loaded or return transfer, and what it
    must clear (None: nothing is checked)."""

    placement: Placement
    leg: str
    task: Task
    cell: Cell | None = None

    @property
    def key(self) -> str:
        """A name unique in the pallet: ``L01-C03-loaded``."""
        return f"L{self.placement.layer:02d}-C{self.placement.case:02d}-{self.leg}"


def _reachable(robot: Robot, pose: np.ndarray, where: str) -> str | None:
    """None, or the one-line reason ``pose`` is out of reach."""
    try:
        check_reachable(robot, pose)
    except UnreachablePoseError as exc:
        return f"{where} {exc}"
    return None


def case_box(spec: PalletSpec, p: Placement) -> Box:
    """A placed case as an obstacle: the case's size, its top face at the place pose."""
    pose = np.asarray(p.pose)  # (one read of the pose, not four array ops)
    return Box.standing(pose[:2], spec.case, top=float(pose[2]), yaw=float(pose[3]), name=f"case L{p.layer:02d}-C{p.case:02d}")


def fixed_obstacles(spec: PalletSpec, cell: CellSpec) -> list[Box]:
    """The obstacles every transfer sees: the pallet's board (from the floor to its top),
    the pick conveyor (the case stands on it at the pick pose) and the cell's own boxes."""
    floor = 0.0 if cell.floor is None else float(cell.floor)
    top = float(spec.origin[2])
    out = [Box.standing(spec.origin[:2], (*spec.board, top - floor), top=top, yaw=math.radians(spec.yaw), name="pallet board")]
    if cell.conveyor is not None:
        belt = float(spec.pick[2]) - float(spec.case[2])
        out.append(Box.standing(spec.pick[:2], (*cell.conveyor, belt - floor), top=belt, name="conveyor"))
    return out + cell.user_boxes()


def _layer_block(spec: PalletSpec, layer: list[Placement]) -> Box | None:
    """A whole layer as one box, when its cases tile their bounding box in the pallet's
    frame exactly (then the box is the same obstacle as the cases); else None."""
    yaw0 = math.radians(spec.yaw)
    c, s = math.cos(-yaw0), math.sin(-yaw0)
    corners, area = [], 0.0
    for p in layer:
        box = case_box(spec, p)
        xy = box.corners()[:4, :2] - np.asarray(spec.origin[:2])
        corners.append(np.column_stack([c * xy[:, 0] - s * xy[:, 1], s * xy[:, 0] + c * xy[:, 1]]))
        area += float(spec.case[0]) * float(spec.case[1])
    pts = np.concatenate(corners)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    size = hi - lo
    if abs(area - size[0] * size[1]) > 1e-6 * max(area, 1e-12):
        return None
    mid = 0.5 * (lo + hi)
    centre = np.asarray(spec.origin[:2]) + np.array(
        [math.cos(yaw0) * mid[0] - math.sin(yaw0) * mid[1], math.sin(yaw0) * mid[0] + math.cos(yaw0) * mid[1]]
    )
    top = float(np.asarray(layer[0].pose)[2])
    return Box.standing(centre, (float(size[0]), float(size[1]), float(spec.case[2])), top=top, yaw=yaw0, name=f"layer {layer[0].layer}")


def stack_obstacles(spec: PalletSpec, placed: list[Placement], blocks: dict[int, Box | None] | None = None) -> list[Box]:
    """The cases placed so far as obstacles: each complete layer as one box where its
    cases tile it (the stack is then a few boxes, not dozens), complete layers on one
    footprint merged into one, the cases of an incomplete layer one by one. ``blocks``:
    the complete layers' boxes found before (layer -> box or None), filled as they are
    found (a pallet's transfers see the same complete layers again and again)."""
    blocks = {} if blocks is None else blocks
    by_layer: dict[int, list[Placement]] = {}
    for p in placed:
        by_layer.setdefault(p.layer, []).append(p)
    full = len(spec.layer_cases())
    out: list[Box] = []
    merged: tuple[int, int] | None = None  # the layers the last box of ``out`` holds, if it is a block
    for k in sorted(by_layer):
        if len(by_layer[k]) == full and k not in blocks:
            blocks[k] = _layer_block(spec, by_layer[k])
        block = blocks[k] if len(by_layer[k]) == full else None
        if block is None:
            out.extend(case_box(spec, p) for p in by_layer[k])
            merged = None
            continue
        last = out[-1] if merged is not None else None
        if last is not None and np.allclose(last.size[:2], block.size[:2]) and np.allclose(last.centre[:2], block.centre[:2]):
            bottom = last.centre[2] - 0.5 * last.size[2]
            height = block.centre[2] + 0.5 * block.size[2] - bottom
            merged = (merged[0], k)
            centre = (last.centre[0], last.centre[1], bottom + 0.5 * height)
            out[-1] = Box(centre, (last.size[0], last.size[1], height), last.yaw, f"layers {merged[0]}-{k}")
        else:
            out.append(block)
            merged = (k, k)
    return out


def transfers(robot: Robot, spec: PalletSpec, cell: CellSpec | None = None) -> tuple[list[Transfer], list[str]]:
    """The pallet's transfers (loaded and return per case, bottom layer first) and the
    cases skipped as out of reach (with ``skip_unreachable``; else the first one raises).

    With a ``cell`` each transfer gets what it must clear (docs/reference/model.md §11): the board, the
    conveyor, the cell's boxes and the cases placed before its own (the loaded transfer to
    case k does not see case k, the return after it does), the loaded one carrying the
    case, the return the empty gripper.

    Raises:
      UnreachablePoseError: the pick pose, or (without ``skip_unreachable``) a place or
        approach pose, is out of reach; the message names the layer, case and pose.
      ConfigError: with a cell, the approach height leaves a carried case closer than the
        margin to the cases beside its place (no transfer could clear them).
    """
    pick = np.asarray(spec.pick, dtype=float)
    h, T = spec.cycle.approach, spec.cycle.transfer
    for pose, what in ((pick, "pallet.pick:"), (approach(pick, h), "pallet.pick + approach:")):
        reason = _reachable(robot, pose, what)
        if reason:
            raise UnreachablePoseError(reason)
    if cell is not None and h - float(spec.case[2]) < cell.margin - 1e-9:
        raise ConfigError(
            f"pallet.cycle.approach = {h:g} m leaves a carried case of height pallet.case[2] = {float(spec.case[2]):g} m "
            f"{h - float(spec.case[2]):.3g} m above the cases beside its place, less than cell.margin = {cell.margin:g} m: "
            "no transfer can clear them (a higher approach, a lower case or a smaller margin)"
        )
    out, skipped, placed, blocks = [], [], [], {}
    fixed = [] if cell is None else fixed_obstacles(spec, cell)
    capacity = 8 * (-(-(len(fixed) + len(spec.layer_cases()) + 2) // 8))  # every transfer's cell in one shape
    for p in placements(spec):
        reason = _reachable(robot, p.pose, f"pallet {p.label}: place") or _reachable(
            robot, approach(p.pose, h), f"pallet {p.label}: approach"
        )
        if reason:
            if not spec.skip_unreachable:
                raise UnreachablePoseError(reason + " (pallet.skip_unreachable=true lists and skips it)")
            skipped.append(reason)
            continue
        above_pick, above_place = jnp.asarray(approach(pick, h)), jnp.asarray(approach(p.pose, h))
        legs = ((above_pick, above_place, spec.case_mass, spec.case), (above_place, above_pick, 0.0, None))
        for leg, (a, b, mass, carried) in zip(LEGS, legs, strict=True):
            task = Task(
                start=a, end=b, duration=jnp.asarray(float(T)), payload=jnp.asarray(float(mass)), name=f"{spec.name} {p.label} {leg}"
            )
            if leg == "return":
                placed.append(p)
            seen = None
            if cell is not None:
                box = tuple(float(x) for x in (carried if carried is not None else cell.gripper))
                obstacles = tuple(fixed + stack_obstacles(spec, placed, blocks))
                seen = Cell(obstacles=obstacles, carried=box, margin=cell.margin, floor=cell.floor, enforce=cell.enforce, capacity=capacity)
            out.append(Transfer(placement=p, leg=leg, task=task, cell=seen))
    if not out:
        raise ConfigError(f"pallet {spec.name!r}: no case can be reached ({len(skipped)} skipped)")
    return out, skipped


__all__ = [
    "LEGS",
    "CycleSpec",
    "PalletSpec",
    "Placement",
    "Transfer",
    "approach",
    "case_box",
    "fixed_obstacles",
    "placements",
    "stack_obstacles",
    "transfers",
]
