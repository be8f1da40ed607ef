"""Sharding the population over devices, and chunking it, change no result.

Two host devices are forced in a subprocess (``XLA_FLAGS`` must be set before JAX starts).
"""

import json
import os
import subprocess
import sys

import jax.numpy as jnp
import numpy as np
import pytest

import jaxpallet as jp

SCRIPT = r"""
import dataclasses, json
import jax, jax.numpy as jnp, numpy as np
import jaxpallet as jp

assert jax.device_count() == 2, jax.devices()
robot, task = jp.load_robot(), jp.load_task("paper")
one = jp.make_problem(robot, task, 8)
two = jp.make_layout("all")
pop = jnp.asarray(np.random.default_rng(0).normal(scale=0.05, size=(50, one.dim)))
f1, _ = jp.population_fitness(one, pop)
f2, _ = jp.population_fitness(one, pop, two)
spec = dataclasses.replace(jp.load_search("ga_paper"), max_generations=20, progress_every=0)
z0 = jp.polynomial_start(robot, task, one)
r1, _ = jp.run_search(spec, one, z0, 0)
r2, _ = jp.run_search(spec, one, z0, 0, layout=two)
print(json.dumps({
    "devices_used": len(f2.sharding.device_set),
    "fitness_max_rel_diff": float(jnp.max(jnp.abs(f2 / f1 - 1))),
    "best_one": float(r1.best_fitness), "best_two": float(r2.best_fitness),
    "best_z_max_diff": float(np.max(np.abs(r1.best - r2.best))),
}))
"""


@pytest.mark.slow  # an end-to-end run (a process of its own, or a whole job): make test-slow
def test_population_sharded_over_two_host_devices_gives_the_same_results():
    env = {**os.environ, "XLA_FLAGS": "--xla_force_host_platform_device_count=2"}
    proc = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True, timeout=600, env=env)
    assert proc.returncode == 0, proc.stderr[-3000:]
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    assert out["devices_used"] == 2
    assert out["fitness_max_rel_diff"] < 1e-12
    assert out["best_two"] == pytest.approx(out["best_one"], rel=1e-12) and out["best_z_max_diff"] < 1e-9


def test_chunked_evaluation_equals_all_at_once(robot, task):
    problem = jp.make_problem(robot, task, 8)
    whole, chunked = jp.make_layout(1, chunk_size=None, precision="float64"), jp.make_layout(1, chunk_size=7, precision="float64")
    pop = jnp.asarray(np.random.default_rng(1).normal(scale=0.05, size=(30, problem.dim)))
    np.testing.assert_allclose(
        np.asarray(jp.population_fitness(problem, pop, chunked)[0]), np.asarray(jp.population_fitness(problem, pop, whole)[0]), rtol=1e-13
    )


def test_bad_layouts():
    with pytest.raises(jp.ConfigError, match=r"evaluator\.devices = 4 must be 1, 'all' or a count up to the 1 device\(s\) here"):
        jp.make_layout(4)
    with pytest.raises(jp.ConfigError, match=r"evaluator\.chunk_size = 0 must be a whole number >= 1, auto or null"):
        jp.make_layout(1, chunk_size=0)
