"""A search method in full: the evolutionary stage (if any), then the refinement (if any)."""

from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from jaxpallet.search.evolution import STOP_REASONS, SearchSpec, run_search
from jaxpallet.search.problem import INFEASIBLE, Problem
from jaxpallet.search.refine import run_refine


def run_method(spec: SearchSpec, problem: Problem, z0: jax.Array, seed: int, label: str = "") -> tuple[np.ndarray, dict[str, Any]]:
    """The evolutionary stage (if any), then the refinement (if any), from ``z0``.

    Returns the best decision vector and what to record: evaluations, generations, stop
    reason, best-energy history (None while no motion within the limits was found),
    refinement stage energies (and violations, under limits), compile and run times. Each
    stage starts from the last and never ends worse (the start is always a candidate), so
    the result's exact fitness is at most that of ``z0``.
    """
    z = jnp.asarray(z0)
    info: dict[str, Any] = {"evaluations": 0, "generations": 0, "invalid": 0, "time": {"compile_s": 0.0, "run_s": 0.0}}
    if spec.evolutionary:
        result, timing = run_search(spec, problem, z, seed, label=label)
        z = jnp.asarray(result.best)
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
    if spec.refine is not None:
        result, timing = run_refine(spec.refine, problem, z)
        z = jnp.asarray(result.best)
        info["evaluations"] += int(result.evaluations)
        info["refine_stage_energy"] = np.asarray(result.stage_energy).tolist()
        if problem.constrained:
            info["refine_stage_violation"] = np.asarray(result.stage_violation).tolist()
        for k in ("compile_s", "run_s"):
            info["time"][k] += timing[k]
    return np.asarray(z), info
