"""XLA's own cost analysis of the population evaluator, per trajectory-sample.

A trajectory-sample is one time sample of one individual's motion through the whole model
(synthesis, inverse dynamics, friction, spring, motor, energy integral). The figures are
those of :func:`~jaxpallet.search.objective.population_fitness` compiled as the searches
compile it (:func:`~jaxpallet.search.programs.compiler_options`, in the precision asked
for, the problem cast to it as a search casts it: :func:`~jaxpallet.search.objective.for_population`),
unchunked: a chunked
program hides its loop body from the analysis. They are properties of the compiled
program, not timings, so they are the same on every run of a machine and jaxlib:
``tests/test_evaluator.py`` bounds the bytes, so that a change that splits the model's
fused loop fails there, and ``experiments/bench/evaluator.py`` prints them beside the
measured throughput.
"""

from __future__ import annotations

import jax

from jaxpallet.search.layout import make_layout
from jaxpallet.search.objective import for_population, population_fitness
from jaxpallet.search.problem import Problem
from jaxpallet.search.programs import compiler_options

COSTS = {"flops": "flops", "transcendentals": "transcendentals", "bytes": "bytes accessed"}
"""The figures reported, by their name here and in XLA's cost analysis."""


def evaluator_cost(problem: Problem, population: jax.Array, precision: str = "float32") -> dict[str, float]:
    """Flops, transcendentals and bytes accessed per trajectory-sample of the population
    fitness of ``population`` (P, dim) in ``precision`` (all at once: no chunks), from
    XLA's cost analysis of the compiled program."""
    whole = make_layout(1, chunk_size=None, precision=precision)
    lowered = population_fitness.lower(for_population(problem, whole), population, whole)
    executable = lowered.compile(compiler_options=compiler_options() or None)
    cost = executable.cost_analysis()
    cost = cost[0] if isinstance(cost, list) else cost
    n = population.shape[0] * problem.grid.size
    return {name: float(cost.get(key, float("nan"))) / n for name, key in COSTS.items()}
