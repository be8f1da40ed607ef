"""What a run compiles: counted from JAX's own events, once per shape, in the record."""

import json

import numpy as np
import pytest

import jaxpallet as jp

BEST_M8_PROGRAMS = 12
"""XLA programs the best preset's run records for M = 8 under the default limits: the
search's one refinement, the CMA-ES search, the polynomial fits, the measures, and a few
small ones (experiments/bench/cold.py counts every program of a fresh process, 26 here,
the import's, the inverse kinematics' and the task's set-up included); the bound leaves
room for a few small ones, not for another refinement per schedule."""


@pytest.fixture(scope="module")
def best8(robot, task):
    return jp.optimize(robot, task, M=8)


def test_the_best_preset_compiles_few_programs_and_says_so(best8):
    t = best8.record.time
    assert t.programs is not None and t.programs <= BEST_M8_PROGRAMS  # (programs this process compiled before are not counted)
    assert (t.compile_s > 0.0) == (t.programs > 0) and (t.cache_s > 0.0) == (t.cache_hits > 0)  # seconds only where it compiled or loaded
    assert t.describe().startswith(f"compiled {t.programs} program")
    assert best8.feasible and best8.total < 0.8 * 1095.42  # more than 20% below the 3-4-5 law


def test_a_second_identical_call_compiles_nothing(robot, task, best8):
    again = jp.optimize(robot, task, M=8)
    assert again.record.time.programs == 0
    assert again.total == pytest.approx(best8.total, rel=1e-12)
    np.testing.assert_array_equal(again.z, best8.z)


def test_compile_counts_round_trip_through_results_json(best8, tmp_path):
    best8.save(tmp_path)
    doc = json.loads((tmp_path / "results.json").read_text())
    written = doc["trajectories"][0]["time"]
    assert written["programs"] == best8.record.time.programs and written["cache_hits"] == best8.record.time.cache_hits
    back = jp.load_result(tmp_path)
    assert back.record.time == best8.record.time


def test_a_compile_log_counts_every_thread(count_compiles):
    """The log sees compiles of a background thread (a prefetched program) too."""
    import threading
    import time

    import jax
    import jax.numpy as jnp

    from jaxpallet._compiles import compile_log

    unique = float(time.time_ns() % 1_000_003)  # a program no persistent cache holds
    x = jnp.ones(17)  # (made outside the log: its own small program is not the one counted)
    with compile_log() as log:
        thread = threading.Thread(target=lambda: jax.jit(lambda x: jnp.sin(x) * unique + 7.0).lower(x).compile())
        thread.start()
        thread.join()
    assert log.programs == 1 and log.compile_s > 0.0
