"""Shared helpers for the benchmarks: medians of repeated runs after warm-up."""

from __future__ import annotations

import os
import platform
import time
from collections.abc import Callable

import jax
import numpy as np


def machine() -> str:
    """A line naming the machine the numbers come from."""
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            names = [line.split(":", 1)[1].strip() for line in fh if line.startswith("model name")]
        cpu = names[0] if names else cpu
    except OSError:
        pass
    devices = ", ".join(sorted({d.device_kind for d in jax.devices()}))
    return f"{cpu}; {os.cpu_count()} CPUs; JAX {jax.__version__} on {jax.device_count()} x {devices}"


def median_time(fn: Callable[[], object], repeats: int = 7, warmup: int = 1, number: int = 1) -> tuple[float, float]:
    """(median, min) seconds per call of ``fn`` (which must block until done)."""
    for _ in range(warmup):
        fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        times.append((time.perf_counter() - t0) / number)
    return float(np.median(times)), float(np.min(times))


def block(x):
    return jax.block_until_ready(x)
