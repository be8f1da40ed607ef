"""An atlas of solved moves: minimum-energy motions on a grid over a region of start and end
poses and payloads, from which the online planner starts (:mod:`jaxpallet.cell.online`).

A region (:class:`AtlasSpec`, the ``atlas:`` config block) is a box of start points, a box
of end points (X, Y, Z in the base frame; a box may be a single point) and a range of
payloads, for one duration and order M; ``points`` says how many grid values each of the
seven coordinates takes (1 for a coordinate that does not vary). Every grid node is one
move, solved by :func:`solve_nodes` (called by :func:`jaxpallet.build_atlas`): by the full
search (the ``best`` preset) and, after the first, also by a refinement from each answer of
the nearest node already solved; a node keeps its distinct low-energy answers (its
*basins*, :func:`distinct`), not only the lowest: neighbouring nodes often lie in different
basins, and a short refinement does not cross between them. With ``searched`` only a
lattice of the nodes (every other value of a coordinate, say) runs the full search; the
nodes between are *filled* from that lattice's atlas as a move is served
(:class:`NodeFiller`: its candidates scored, the best refined, each checked), for a
fraction of a search's cost: a fine grid, whose interpolation starts a move closer to its
minimum and predicts that minimum closer, for the searches of a coarse one. The tool yaw does not enter:
the wrist carries no energy and follows its polynomial law whatever the yaw.

A move inside the region starts from its cell's corners (:meth:`Atlas.candidates`): the
multilinear interpolation of their best answers (a decision vector is the motion's shape
beyond the rest-to-rest constraints, so it carries over between moves), whose energies
interpolate to the prediction of its minimum, and each corner's basins. An atlas is one
``.npz`` file (:mod:`jaxpallet.io.atlas_files`) read back by :func:`load_atlas`, which
refuses a file that is not an atlas.
"""

from __future__ import annotations

import dataclasses
import itertools
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import jax.numpy as jnp
import numpy as np

from jaxpallet._version import __version__
from jaxpallet.cell.serve import LAWS, Call, Refined, refine_calls, with_laws
from jaxpallet.errors import ConfigError, DataFileError
from jaxpallet.io.atlas_files import NodeStore, read_atlas, write_atlas
from jaxpallet.io.configs import load_preset
from jaxpallet.io.stores import fingerprint, result_fingerprint
from jaxpallet.model.limits import DEFAULT, LimitsSpec
from jaxpallet.model.robot import Robot
from jaxpallet.model.task import RATED_PAYLOAD, Task
from jaxpallet.motion.fourier import samples_for_order
from jaxpallet.plan.answer import checked, feasibility_first
from jaxpallet.plan.api import Result, optimize
from jaxpallet.plan.execute import execute_fourier
from jaxpallet.plan.runs import limits_spec, run_plan, search_spec
from jaxpallet.search.evolution import SearchSpec
from jaxpallet.search.problem import Problem, make_problem, resampled, retarget
from jaxpallet.search.refine import RefineSpec, load_refine
from jaxpallet.spec import Array, Items, Maybe, Real, Reals, Whole, Wholes, field, from_config, invalid, settings

COORDINATES = ("start X", "start Y", "start Z", "end X", "end Y", "end Z", "payload")
"""The seven coordinates of a move in an atlas: its start and end points (m) and payload (kg)."""

POINT = Array(shape=(3,), what="a point (X, Y, Z) of 3 numbers")


@dataclasses.dataclass(frozen=True)
class AtlasSpec:
    """The region an atlas covers and its grid (the ``atlas:`` block).

    Attributes:
      start_low, start_high: corners of the box of start points (X, Y, Z), m.
      end_low, end_high: corners of the box of end points, m.
      payload_low, payload_high: the payloads, kg (at most the rated 120 kg).
      duration: every move's duration T, s.
      M: the Fourier law's order.
      points: evenly spaced grid values per coordinate (:data:`COORDINATES`), 7 whole
        numbers (1 where a coordinate does not vary); ``extra`` adds more.
      tolerance: how far outside the region a move still counts as inside, m and kg.
      basins: the distinct answers a node keeps, at most (:func:`distinct`).
      searched: the stride, per coordinate, of the evenly spaced values whose nodes the full
        search solves (None: every one); each ``points - 1`` a multiple of it. The other
        nodes (the fill) are served from that lattice's atlas as a move is
        (:class:`NodeFiller`): a fine grid for the cost of a coarse one's searches.
      extra: values added to a coordinate's evenly spaced ones, 7 entries (null, or a list
        of values inside the coordinate's range): where the energy kinks, a grid value there
        (the start's height for the end's: a level move lifts nothing, and the drives do not
        regenerate what a lowering gives back). Their nodes are filled.
    """

    SETTING = "atlas setting"

    start_low: Any = field(rule=POINT, unit="m")
    start_high: Any = field(rule=POINT, unit="m")
    end_low: Any = field(rule=POINT, unit="m")
    end_high: Any = field(rule=POINT, unit="m")
    payload_low: float = field(0.0, rule=Real(min=0.0, max=RATED_PAYLOAD), unit="kg")
    payload_high: float = field(RATED_PAYLOAD, rule=Real(min=0.0, max=RATED_PAYLOAD), unit="kg")
    duration: float = field(3.0, rule=Real(above=0.0, max=60.0), unit="s")
    M: int = field(8, rule=Whole(min=3, max=200))
    points: tuple[int, ...] = field((1, 1, 1, 4, 3, 3, 4), rule=Wholes(min=1))
    tolerance: float = field(1e-6, rule=Real(min=0.0, max=0.1))
    basins: int = field(3, rule=Whole(min=1, max=8), added="0.3.0")
    searched: tuple[int, ...] | None = field(None, rule=Maybe(Wholes(min=1)), added="0.3.0")
    extra: tuple[tuple[float, ...] | None, ...] | None = field(None, rule=Maybe(Items(Maybe(Reals()))), added="0.3.0")

    def check(self, prefix: str) -> None:
        """Rules between fields (``spec.from_config`` calls this last)."""
        if len(self.points) != len(COORDINATES):
            raise invalid(
                prefix, self, "points", f"must hold {len(COORDINATES)} whole numbers, one per coordinate ({', '.join(COORDINATES)})"
            )
        low, high = self.low, self.high
        for i in np.flatnonzero(low > high):
            raise ConfigError(f"{prefix}: the {COORDINATES[i]} range [{low[i]:g}, {high[i]:g}] is empty (low above high)")
        for i in np.flatnonzero((low == high) & (np.asarray(self.points) > 1)):
            raise invalid(prefix, self, "points", f"asks {self.points[i]} values of {COORDINATES[i]}, whose range is a single value")
        if self.searched is not None:
            if len(self.searched) != len(COORDINATES):
                raise invalid(prefix, self, "searched", f"must hold {len(COORDINATES)} whole numbers, one per coordinate")
            for name, n, s in zip(COORDINATES, self.points, self.searched, strict=True):
                if (n - 1) % s:
                    raise invalid(prefix, self, "searched", f"the {name} stride {s} does not divide its {n} points' {n - 1} intervals")
        if self.extra is not None:
            if len(self.extra) != len(COORDINATES):
                raise invalid(prefix, self, "extra", f"must hold {len(COORDINATES)} entries (null or a list of values), one per coordinate")
            for name, lo, hi, even, values in zip(COORDINATES, low, high, self.even_axes(), self.extra, strict=True):
                for v in values or ():
                    if not lo < v < hi or np.any(np.isclose(even, v, rtol=0.0, atol=1e-9)):
                        why = f"the {name} value {v:g} must lie inside ({lo:g}, {hi:g}) and off its even grid"
                        raise invalid(prefix, self, "extra", why)

    @property
    def low(self) -> np.ndarray:
        return np.concatenate([np.asarray(self.start_low), np.asarray(self.end_low), [self.payload_low]])

    @property
    def high(self) -> np.ndarray:
        return np.concatenate([np.asarray(self.start_high), np.asarray(self.end_high), [self.payload_high]])

    def even_axes(self) -> list[np.ndarray]:
        """The evenly spaced values of each coordinate (``points`` of them)."""
        return [np.linspace(lo, hi, n) for lo, hi, n in zip(self.low, self.high, self.points, strict=True)]

    def axes(self) -> list[np.ndarray]:
        """The grid values of each coordinate: the evenly spaced ones and the ``extra``."""
        extra = self.extra or (None,) * len(COORDINATES)
        return [np.unique(np.concatenate([a, np.asarray(e or (), float)])) for a, e in zip(self.even_axes(), extra, strict=True)]

    @property
    def shape(self) -> tuple[int, ...]:
        """The grid values per coordinate (``points`` with the ``extra``)."""
        return tuple(len(a) for a in self.axes())

    def nodes(self) -> np.ndarray:
        """Every node's coordinates, (n, 7), the last coordinate varying fastest."""
        return np.array(list(itertools.product(*self.axes())), dtype=float)

    def lattice(self) -> tuple[AtlasSpec, np.ndarray]:
        """The region on the grid of the searched nodes (every ``searched``-th of each
        coordinate's evenly spaced values, none of the ``extra``; the grid itself when
        neither is set) and those nodes' indices in this grid, in that grid's order."""
        if self.searched is None and self.extra is None:
            return self, np.arange(int(np.prod(self.shape)))
        searched = self.searched or (1,) * len(COORDINATES)
        points = tuple((n - 1) // s + 1 for n, s in zip(self.points, searched, strict=True))
        per_axis = [
            np.searchsorted(axis, even[::s]) for axis, even, s in zip(self.axes(), self.even_axes(), searched, strict=True)
        ]  # (the lattice's values are grid values: their positions on each axis)
        strides = np.cumprod([1, *self.shape[::-1]])[:-1][::-1]
        index = np.array([int(np.dot(i, strides)) for i in itertools.product(*per_axis)])
        return dataclasses.replace(self, points=points, searched=None, extra=None), index


def coordinates(task: Task) -> np.ndarray:
    """A move's seven atlas coordinates: start and end points (m) and payload (kg)."""
    return np.concatenate([np.asarray(task.start, dtype=float)[:3], np.asarray(task.end, dtype=float)[:3], [float(task.payload)]])


def move_task(spec: AtlasSpec, x: np.ndarray, name: str = "atlas node") -> Task:
    """The move of a node (tool yaw 0 at both ends)."""
    start, end = jnp.asarray(np.append(x[:3], 0.0)), jnp.asarray(np.append(x[3:6], 0.0))
    return Task(start=start, end=end, duration=jnp.asarray(float(spec.duration)), payload=jnp.asarray(float(x[6])), name=name)


@dataclasses.dataclass(frozen=True)
class Candidate:
    """A warm start the atlas offers for a move: a decision vector, the energy it predicts
    for the move from it (J), and where it comes from."""

    z: np.ndarray
    predicted: float
    source: str


@dataclasses.dataclass(frozen=True)
class Atlas:
    """Solved moves on a region's grid, each node with up to ``basins`` distinct answers.

    Attributes:
      spec: the region and grid.
      z: (nodes, basins, dim) every node's answers (the Fourier family of order ``spec.M``),
        lowest energy first; energy: (nodes, basins) their total energies, J (the exact
        model, on max(1000, 8 M) samples; +inf where a node has fewer answers); feasible:
        (nodes, basins) whether each is within the limits.
      limits: the limits settings the nodes were planned under (plain data).
      robot: the fingerprint of the robot's parameters they were planned for.
      built_s: seconds spent solving the nodes (a build resumed from nodes saved before
        0.2.0 counts only those it solved itself).
    """

    spec: AtlasSpec
    z: np.ndarray
    energy: np.ndarray
    feasible: np.ndarray
    limits: dict[str, Any]
    robot: str
    built_s: float = 0.0

    @property
    def basins(self) -> int:
        return int(self.z.shape[1])

    def covers(self, task: Task) -> bool:
        """Whether a move lies in the region (within ``spec.tolerance``) with its duration."""
        x, s = coordinates(task), self.spec
        inside = np.all(x >= s.low - s.tolerance) and np.all(x <= s.high + s.tolerance)
        return bool(inside and abs(float(task.duration) - s.duration) <= 1e-9 * s.duration)

    def interpolate(self, task: Task) -> tuple[np.ndarray, float, np.ndarray]:
        """For a move in the region: the multilinear interpolation of its cell's corners'
        best answers, that of their energies (the predicted minimum, J), and the best
        answer of the nearest node."""
        weights = self._weights(coordinates(task))
        index = np.array(list(weights))
        w = np.array(list(weights.values()))
        nearest = index[int(np.argmax(w))]
        return w @ self.z[index, 0], float(w @ self.energy[index, 0]), self.z[nearest, 0]

    def candidates(self, task: Task, count: int = 8) -> tuple[list[Candidate], float]:
        """Up to ``count`` warm starts for a move, and the predicted minimum (J): the
        interpolation of the cell's corners' best answers, then every basin of the cell's
        corners, nearest corner first. A move outside the region gets the basins of the
        nodes nearest to it (clamped into the region), its prediction the nearest node's."""
        x = coordinates(task)
        weights = self._weights(x)
        index = np.array(list(weights))
        w = np.array(list(weights.values()))
        predicted = float(w @ self.energy[index, 0])
        out = [Candidate(w @ self.z[index, 0], predicted, "atlas")]
        for k in np.argsort(-w, kind="stable"):
            node = int(index[k])
            for b in range(self.basins):
                if np.isfinite(self.energy[node, b]) and len(out) < count:
                    out.append(Candidate(self.z[node, b], float(self.energy[node, b]), f"atlas node {node} basin {b}"))
        return out, predicted

    def _weights(self, x: np.ndarray) -> dict[int, float]:
        """Node index → multilinear weight, for the cell around x (x clamped to the region)."""
        axes, shape = self.spec.axes(), self.spec.shape
        strides = np.cumprod([1, *shape[::-1]])[:-1][::-1]  # the last coordinate varies fastest
        per_axis = []
        for d, (axis, n) in enumerate(zip(axes, shape, strict=True)):
            if n == 1:
                per_axis.append([(0, 1.0)])
                continue
            xd = float(np.clip(x[d], axis[0], axis[-1]))
            i = int(np.clip(np.searchsorted(axis, xd, side="right") - 1, 0, n - 2))
            s = (xd - axis[i]) / (axis[i + 1] - axis[i])
            per_axis.append([(i, 1.0 - s), (i + 1, s)])
        out: dict[int, float] = {}
        for corner in itertools.product(*per_axis):
            node = int(sum(i * stride for (i, _), stride in zip(corner, strides, strict=True)))
            out[node] = out.get(node, 0.0) + float(np.prod([w for _, w in corner]))
        return out

    def save(self, path: str | Path) -> Path:
        """Write the atlas as one ``.npz`` file (:mod:`jaxpallet.io.atlas_files`)."""
        meta = {
            "version": __version__,
            "spec": atlas_document(self.spec),
            "limits": self.limits,
            "robot": self.robot,
            "built_s": self.built_s,
        }
        return write_atlas(Path(path), self.z, self.energy, self.feasible, meta)


def atlas_document(spec: AtlasSpec) -> dict[str, Any]:
    """A region as plain data (the ``atlas:`` settings it is read from)."""
    plain = lambda v: None if v is None else np.asarray(v).tolist()
    out = {f.name: plain(getattr(spec, f.name)) for f in dataclasses.fields(AtlasSpec) if f.name != "extra"}
    return out | {"extra": None if spec.extra is None else [plain(v) for v in spec.extra]}


def robot_key(robot: Robot) -> str:
    """The fingerprint of a robot's parameters (an atlas is valid for that robot only)."""
    return fingerprint({"what": "atlas robot"}, robot)


PACKAGED = Path(__file__).resolve().parents[1] / "atlas_default.npz"
"""The default pallet's atlas (configs/atlas/default.yaml, built by experiment=atlas) as it
ships in the package."""
PACKAGED_RETURN = Path(__file__).resolve().parents[1] / "atlas_return.npz"
"""The atlas of the default pallet's return moves (configs/atlas/return.yaml: from above
any case of the pallet back to above the pick point, empty) as it ships in the package."""


def load_atlas(path: str | Path) -> Atlas:
    """An atlas written by :meth:`Atlas.save` (or by an earlier version, one basin per
    node); ``"default"``: the packaged one (:data:`PACKAGED`).

    Raises:
      DataFileError: the file is missing, not an ``.npz``, or not an atlas (one line naming it).
    """
    path = PACKAGED if str(path) == "default" else Path(path)
    z, energy, feasible, meta = read_atlas(path)
    spec = from_config(AtlasSpec, meta["spec"], f"{path} atlas")
    n = int(np.prod(spec.shape))
    if z.shape[0] != n:
        raise DataFileError(f"{path}: a corrupt atlas ({z.shape[0]} nodes for a grid of {n})")
    return Atlas(spec, z, energy, feasible, dict(meta.get("limits") or {}), str(meta.get("robot", "")), float(meta.get("built_s", 0.0)))


def check_atlas(atlas: Atlas, robot: Robot, limits: LimitsSpec, M: int) -> None:
    """Refuse an atlas planned for another robot, other limits or another order."""
    if atlas.robot != robot_key(robot):
        raise ConfigError("atlas: it was built for another robot (its parameters differ): build one for this robot (experiment=atlas)")
    if atlas.limits != dataclasses.asdict(limits):
        raise ConfigError("atlas: it was built under other limits than the planner's: build one with the same limits")
    if atlas.spec.M != M:
        raise ConfigError(f"atlas: it was built for M = {atlas.spec.M}, the planner plans M = {M}")


# ----------------------------------------------------------------------------- building


Node = tuple[np.ndarray, np.ndarray, np.ndarray]
"""One node's answers (basins, dim), their energies and feasibility (basins,)."""


def distinct(answers: list[tuple[np.ndarray, float, bool]], basins: int, spread: float = 0.03) -> Node:
    """The distinct low-energy answers of a node, lowest first, at most ``basins``, padded
    (energy +inf, infeasible): answers within the limits first; two answers are one basin
    when their energies agree to 1e-4 or their vectors to 5%; an answer more than
    ``spread`` above the lowest is dropped."""
    ranked = sorted(answers, key=lambda a: feasibility_first(a[2], a[1], a[1]))  # (a node keeps no excess: outside, by energy)
    kept: list[tuple[np.ndarray, float, bool]] = []
    for z, e, ok in ranked:
        if kept and (ok != kept[0][2] or e > kept[0][1] * (1.0 + spread)):
            continue
        same = any(abs(e - k[1]) <= 1e-4 * abs(k[1]) or np.linalg.norm(z - k[0]) <= 0.05 * max(np.linalg.norm(k[0]), 1e-12) for k in kept)
        if not same:
            kept.append((np.asarray(z, float), float(e), bool(ok)))
        if len(kept) == basins:
            break
    dim = np.asarray(ranked[0][0]).shape[-1]
    z = np.zeros((basins, dim))
    energy, feasible = np.full(basins, np.inf), np.zeros(basins, bool)
    for b, (zk, ek, ok) in enumerate(kept):
        z[b], energy[b], feasible[b] = zk, ek, ok
    z[len(kept) :] = kept[0][0]
    return z, energy, feasible


Fill = Callable[["Atlas", list[Task]], list[Node]]
"""How the nodes off the searched lattice are solved: (the lattice's atlas, their moves) ->
their answers (:class:`NodeFiller`)."""

FILL_CHUNK = 64
"""Fill nodes served (and saved) together: an interrupted fill loses at most one chunk."""


def solve_nodes(
    robot: Robot,
    spec: AtlasSpec,
    *,
    limits: LimitsSpec | None = None,
    solve: Callable[[Task, Node | None], Node],
    fill: Fill | None = None,
    store: NodeStore | None = None,
    progress: Callable[[str], None] = lambda line: None,
) -> Atlas:
    """Solve every node of ``spec``'s grid: the nodes of its searched lattice
    (:meth:`AtlasSpec.lattice`: every node of a region without ``searched`` and ``extra``) in grid order by
    ``solve(task, neighbour)``, which returns the node's answers (:data:`Node`) given those
    of the nearest lattice node solved so far (coordinates scaled to the region's size;
    None for the first); then the rest by ``fill`` from the lattice's atlas, in chunks of
    :data:`FILL_CHUNK`. Nodes already in ``store`` are read back, and so is a node another
    process building into the same folder has solved meanwhile; each new one is saved there
    as it is solved."""
    limits = DEFAULT if limits is None else limits
    nodes = spec.nodes()
    scale = np.where(spec.high > spec.low, spec.high - spec.low, 1.0)
    solved, earlier_s = ({}, 0.0) if store is None else store.load()
    if solved:
        progress(f"[atlas] {len(solved)} of {len(nodes)} nodes read back from {store.folder}")
    t0 = time.perf_counter()
    coarse, lattice = spec.lattice()
    for i in lattice:
        found = None if i in solved or store is None else store.read(i)  # solved by a process sharing the folder
        if found is not None:
            solved[i] = found
        if i in solved:
            continue
        done = [k for k in lattice if k in solved]  # (the lattice's own: a fill node is no neighbour of a searched one)
        neighbour = solved[done[int(np.argmin(np.sum(((nodes[done] - nodes[i]) / scale) ** 2, axis=1)))]] if done else None
        t_node = time.perf_counter()
        solved[i] = solve(move_task(spec, nodes[i], f"atlas node {i}"), neighbour)
        if store is not None:
            store.save(i, *solved[i], seconds=time.perf_counter() - t_node)
        if len(solved) % 10 == 0 or len(solved) == len(lattice):
            progress(f"[atlas] {len(solved)}/{len(nodes)} nodes, {time.perf_counter() - t0:.0f} s")
    rest = [i for i in range(len(nodes)) if i not in solved]
    if rest:
        if fill is None:
            raise ConfigError("atlas: a grid with searched nodes needs a fill (build_atlas gives one)")
        searched = _atlas(robot, coarse, [solved[i] for i in lattice], limits, 0.0)
        for c in range(0, len(rest), FILL_CHUNK):
            chunk = rest[c : c + FILL_CHUNK]
            t_chunk = time.perf_counter()
            answers = fill(searched, [move_task(spec, nodes[i], f"atlas node {i}") for i in chunk])
            share = (time.perf_counter() - t_chunk) / len(chunk)
            for i, node in zip(chunk, answers, strict=True):
                solved[i] = node
                if store is not None:
                    store.save(i, *node, seconds=share)
            progress(f"[atlas] {len(solved)}/{len(nodes)} nodes (filled), {time.perf_counter() - t0:.0f} s")
    return _atlas(robot, spec, [solved[i] for i in range(len(nodes))], limits, earlier_s + time.perf_counter() - t0)


def _atlas(robot: Robot, spec: AtlasSpec, solved: list[Node], limits: LimitsSpec, seconds: float) -> Atlas:
    """The atlas of solved nodes (in grid order), their basins padded to the most any keeps."""
    basins = max(node[0].shape[0] for node in solved)
    pad = lambda a, fill: np.concatenate([a, np.repeat(fill(a), basins - a.shape[0], axis=0)]) if a.shape[0] < basins else a
    z = np.stack([pad(node[0], lambda a: a[:1]) for node in solved])
    energy = np.stack([pad(node[1], lambda a: np.full(1, np.inf)) for node in solved])
    feasible = np.stack([pad(node[2], lambda a: np.zeros(1, bool)) for node in solved])
    return Atlas(spec, z, energy, feasible, dataclasses.asdict(limits), robot_key(robot), seconds)


def optimize_from(robot: Robot, task: Task, M: int, search: SearchSpec, limits, samples: int, start: np.ndarray) -> Result:
    """:func:`jaxpallet.optimize`'s run from a given start (a warm start of the same family)."""
    plan = run_plan(M=M, search=search, limits=limits, samples=samples, name=task.name)
    record, z = execute_fourier(plan, robot, task, start=start, started_from="a neighbouring atlas node")
    return Result(robot, task, plan, record, z)


@dataclasses.dataclass(frozen=True)
class NodeSolver:
    """How a node is solved: the order, the full search, the limits, the report grid and
    the basins kept."""

    M: int
    search: SearchSpec
    limits: LimitsSpec
    samples: int
    basins: int

    def __call__(self, robot: Robot, task: Task, neighbour: Node | None) -> Node:
        """A node's distinct answers (:func:`distinct`): the full search, and a refinement
        (``configs/refine/atlas.yaml``) from each answer of the nearest node solved before
        (a neighbour's basin is not always the node's best, and the full search alone may
        land in another basin than its neighbours)."""
        full = optimize(robot, task, M=self.M, search=self.search, limits=self.limits, samples=self.samples)
        answers = [(np.asarray(full.z), full.total, full.feasible)]
        if neighbour is not None:
            warm = SearchSpec(name="atlas build", strategy="none", refine=load_refine("atlas"))
            for zb, eb in zip(neighbour[0], neighbour[1], strict=True):
                if np.isfinite(eb):
                    r = optimize_from(robot, task, self.M, warm, self.limits, self.samples, zb)
                    answers.append((np.asarray(r.z), r.total, r.feasible))
        return distinct(answers, self.basins)


@dataclasses.dataclass(frozen=True)
class NodeFiller:
    """How the nodes off the searched lattice are solved: each served from the lattice's
    atlas as a move is (:mod:`jaxpallet.cell.serve`): its ``candidates`` (the interpolation
    of its cell's corners, their basins nearest first, the polynomial paths) scored, the
    ``basins`` best refined by ``refine`` (``configs/refine/atlas_fill.yaml``) on the
    refinement's grid, max(300, 4 M) samples, each measured on the report grid and checked
    on the dense grid, the distinct answers kept (:func:`distinct`). The moves of a chunk
    are served side by side on the machine's cores."""

    M: int
    limits: LimitsSpec
    samples: int
    basins: int
    refine: RefineSpec
    candidates: int = 10

    def __call__(self, robot: Robot, lattice: Atlas, tasks: list[Task]) -> list[Node]:
        search = SearchSpec(name="atlas fill", strategy="none", refine=self.refine)
        plan = run_plan(M=self.M, search=search, limits=self.limits, samples=self.samples, name="atlas fill")
        report = make_problem(robot, tasks[0], self.M, samples=self.samples, limits=self.limits)
        coarse = resampled(report, max(300, 4 * self.M))
        calls = [self._call(robot, lattice, plan, (report, coarse), task) for task in tasks]

        def node(call: Call, refined: Refined, seconds: float) -> Node:
            seen = [checked(call.plan, call.report, c.z) for c in refined.tried]
            return distinct([(c.z, c.total, c.feasibility.feasible) for c in seen], self.basins)

        return refine_calls(calls, self.refine, min(self.basins, self.candidates), node)

    def _call(self, robot: Robot, lattice: Atlas, plan, templates: tuple[Problem, Problem], task: Task) -> Call:
        report, coarse = (retarget(p, robot, task, self.limits) for p in templates)
        offered, predicted = lattice.candidates(task, self.candidates - len(LAWS))
        starts, sources = with_laws(report, [c.z for c in offered], [c.source for c in offered], self.candidates)
        return Call(task, dataclasses.replace(plan, name=task.name), coarse, report, starts, tuple(sources), predicted, True)


def build_key(robot: Robot, spec: AtlasSpec, limits: LimitsSpec, search: SearchSpec, basins: int, fill: RefineSpec | None) -> str:
    """The fingerprint a build's node store is kept under: the region, the limits, the full
    search, the basins kept and (a grid with filled nodes) the fill's refinement. A region
    without ``searched`` or ``extra`` keeps the fingerprint builds had before the fill."""
    document = {k: v for k, v in atlas_document(spec).items() if not (k in ("searched", "extra") and v is None)}
    content = {"spec": document, "limits": dataclasses.asdict(limits), "search": dataclasses.asdict(search), "basins": basins}
    if spec.searched is not None or spec.extra is not None:
        content["fill"] = settings(fill)
    return result_fingerprint(content, robot)


def _builders(spec: AtlasSpec, limits: Any, search: str | Mapping | SearchSpec, basins: int | None) -> tuple[NodeSolver, NodeFiller]:
    """How a build solves its lattice's nodes and fills the rest."""
    basins = spec.basins if basins is None else int(basins)
    solver = NodeSolver(spec.M, search_spec(search), limits_spec(limits), samples_for_order(spec.M), basins)
    return solver, NodeFiller(spec.M, solver.limits, solver.samples, basins, load_refine("atlas_fill"))


def node_store(
    robot: Robot,
    spec: AtlasSpec,
    folder: str | Path,
    *,
    limits: Any = None,
    search: str | Mapping | SearchSpec = "best",
    basins: int | None = None,
) -> NodeStore:
    """The node store of a build of ``spec`` into ``folder`` (as :func:`build_atlas` keeps
    it, under :func:`build_key`)."""
    solver, filler = _builders(spec, limits, search, basins)
    return NodeStore(Path(folder) / "nodes", build_key(robot, spec, solver.limits, solver.search, solver.basins, filler.refine))


def build_atlas(
    robot: Robot,
    region: AtlasSpec | Mapping | None = None,
    *,
    limits: Any = None,
    search: str | Mapping | SearchSpec = "best",
    basins: int | None = None,
    folder: str | Path | None = None,
    progress: Callable[[str], None] = lambda line: None,
) -> Atlas:
    """The atlas of a region (None: ``configs/atlas/default.yaml``, the default pallet's
    volume, payloads 0 to 120 kg): every node solved as :func:`solve_nodes` says, the
    searched ones by a :class:`NodeSolver`, the rest (a region with ``searched``) by a
    :class:`NodeFiller`, keeping up to ``basins`` (None: the region's ``basins``) distinct
    answers a node. ``folder``: keep each solved node there, so that an interrupted build
    resumes (several processes may build into one folder)."""
    spec = (
        region
        if isinstance(region, AtlasSpec)
        else from_config(AtlasSpec, load_preset("atlas", "default") if region is None else region, "atlas")
    )
    solver, filler = _builders(spec, limits, search, basins)
    store = None if folder is None else node_store(robot, spec, folder, limits=limits, search=search, basins=basins)
    solve = lambda task, neighbour: solver(robot, task, neighbour)
    fill = lambda lattice, tasks: filler(robot, lattice, tasks)
    return solve_nodes(robot, spec, limits=solver.limits, solve=solve, fill=fill, store=store, progress=progress)
