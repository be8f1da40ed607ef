"""A search method in full: the evolutionary stage (if any), then the refinement (if any),
for one problem or for a batch of problems of the same shapes in one compiled program."""

from __future__ import annotations

from functools import lru_cache
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from jaxpallet.search._compile import compiled, run_timed
from jaxpallet.search.evolution import STOP_REASONS, SearchResult, SearchSpec, compiled_search, run_search
from jaxpallet.search.problem import INFEASIBLE, Problem
from jaxpallet.search.refine import RefineResult, RefineSpec, compiled_refine, run_refine


def _new_info() -> dict[str, Any]:
    return {"evaluations": 0, "generations": 0, "invalid": 0, "time": {"compile_s": 0.0, "run_s": 0.0}}


def _add_search(info: dict[str, Any], result: SearchResult, timing: dict[str, float]) -> None:
    history = np.asarray(result.history)
    info.update(
        evaluations=int(result.evaluations),
        generations=int(result.generations),
        invalid=int(result.invalid),
        stop_reason=STOP_REASONS[int(result.stop)],
        history=[float(h) if h < INFEASIBLE else None for h in history[np.isfinite(history)]],
    )
    for k in ("compile_s", "run_s"):
        info["time"][k] += timing[k]


def _add_refine(info: dict[str, Any], result: RefineResult, timing: dict[str, float], constrained: bool) -> None:
    info["evaluations"] += int(result.evaluations)
    info["refine_stage_energy"] = np.asarray(result.stage_energy).tolist()
    if constrained:
        info["refine_stage_violation"] = np.asarray(result.stage_violation).tolist()
    for k in ("compile_s", "run_s"):
        info["time"][k] += timing[k]


def run_method(spec: SearchSpec, problem: Problem, z0: jax.Array, seed: int, label: str = "") -> tuple[np.ndarray, dict[str, Any]]:
    """The evolutionary stage (if any), then the refinement (if any), from ``z0``.

    Returns the best decision vector and what to record: evaluations, generations, stop
    reason, best-energy history (None while no motion within the limits was found),
    refinement stage energies (and violations, under limits), compile and run times. Each
    stage starts from the last and never ends worse (the start is always a candidate), so
    the result's exact fitness is at most that of ``z0``.
    """
    z = jnp.asarray(z0)
    info = _new_info()
    if spec.evolutionary:
        result, timing = run_search(spec, problem, z, seed, label=label)
        z = jnp.asarray(result.best)
        _add_search(info, result, timing)
    if spec.refine is not None:
        result, timing = run_refine(spec.refine, problem, z)
        z = jnp.asarray(result.best)
        _add_refine(info, result, timing, problem.constrained)
    return np.asarray(z), info


def stack(trees: list[Any]) -> Any:
    """Pytrees of equal structure and shapes stacked along a new leading axis."""
    return jax.tree_util.tree_map(lambda *leaves: jnp.stack(leaves), *trees)


def _unstack(tree: Any, i: int) -> Any:
    return jax.tree_util.tree_map(lambda leaf: leaf[i], tree)


def _over(fn, args: tuple, batch_size: int):
    """``fn`` over the leading axis of ``args``: ``batch_size`` side by side (vmap), the
    groups one after another (``lax.map``); 1: no vmap at all (a vmap of width 1 would
    still turn every ``cond`` of the loops into a ``select`` of both branches)."""
    return jax.lax.map(lambda a: fn(*a), args, batch_size=None if batch_size == 1 else batch_size)


@lru_cache(maxsize=16)
def _batched_search(spec: SearchSpec, dim: int, batch_size: int):
    one = compiled_search(spec, dim)
    return jax.jit(lambda problems, keys, z0: _over(one, (problems, keys, z0), batch_size))


@lru_cache(maxsize=16)
def _batched_refine(spec: RefineSpec, batch_size: int):
    one = compiled_refine(spec)
    return jax.jit(lambda problems, z0: _over(one, (problems, z0), batch_size))


def run_method_batched(
    spec: SearchSpec, problems: Problem, z0: jax.Array, seed: int, batch_size: int = 1
) -> tuple[list[np.ndarray], list[dict[str, Any]]]:
    """:func:`run_method` for B problems at once, in one compiled program per stage.

    Args:
      problems: B problems of the same shapes and static settings, stacked
        (:func:`stack`); z0: (B, dim) their starts; seed: the evolutionary stage's seed
        (every problem gets the same key, as if each ran alone).
      batch_size: how many problems run side by side under ``vmap``; the rest of the batch
        runs after them inside the same program (``lax.map``). 1: one after another,
        best on a CPU, where a batched loop runs every member's branches and as many
        steps as its slowest member; B: all side by side, best on an accelerator.

    Returns:
      per problem, the best decision vector and its info, as :func:`run_method` gives them
      (its compile and run times are the batch's, shared evenly).
    """
    B = int(z0.shape[0])
    z = jnp.asarray(z0)
    infos = [_new_info() for _ in range(B)]
    constrained = problems.constrained
    if spec.evolutionary:
        keys = jnp.stack([jax.random.key(seed)] * B)
        fn = _batched_search(spec, int(z.shape[1]), batch_size)
        executable, compile_s = compiled(("batched", spec, batch_size), fn, problems, keys, z, allow_rank_promotion=True)
        result, run_s = run_timed(executable, problems, keys, z)
        z = jnp.asarray(result.best)
        for i, info in enumerate(infos):
            _add_search(info, _unstack(result, i), {"compile_s": compile_s / B, "run_s": run_s / B})
    if spec.refine is not None:
        fn = _batched_refine(spec.refine, batch_size)
        executable, compile_s = compiled(("batched", spec.refine, batch_size), fn, problems, z)
        result, run_s = run_timed(executable, problems, z)
        z = jnp.asarray(result.best)
        for i, info in enumerate(infos):
            _add_refine(info, _unstack(result, i), {"compile_s": compile_s / B, "run_s": run_s / B}, constrained)
    return [np.asarray(z[i]) for i in range(B)], infos
