"""A joint motion sampled in time (q, q̇, q̈, jerk of all four joints) and its jerk summary.

The energy model reads joints 1-3; the wrist (joint 4) is planned kinematically (§2.3).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from jaxpallet._pytree import pytree_dataclass
from jaxpallet.records import JerkSummary


@pytree_dataclass
class Motion:
    """A sampled joint motion: each field (N, J) (J = 4 for the robot), rad, rad/s, rad/s², rad/s³."""

    q: jax.Array
    qd: jax.Array
    qdd: jax.Array
    jerk: jax.Array

    def joined(self, other: Motion) -> Motion:
        """The joints of ``self`` followed by those of ``other`` (same samples)."""
        cat = lambda a, b: jnp.concatenate([a, b], axis=-1)
        return Motion(q=cat(self.q, other.q), qd=cat(self.qd, other.qd), qdd=cat(self.qdd, other.qdd), jerk=cat(self.jerk, other.jerk))


def jerk_measures(jerk: jax.Array, weights: jax.Array) -> tuple[jax.Array, jax.Array]:
    """Peak |jerk| and RMS jerk of joints 1-3 over a sampled motion, (3,) each, rad/s³
    (traceable: for compiled reports).

    Args:
      jerk: (N, ≥ 3) jerk samples; weights: (N,) their quadrature weights (the RMS is
        √(∫ jerk² dt / T)).
    """
    j = jnp.asarray(jerk)[:, :3]
    rms = jnp.sqrt(jnp.tensordot(weights, j**2, axes=(0, 0)) / jnp.sum(weights))
    return jnp.max(jnp.abs(j), axis=0), rms


def jerk_summary(jerk: jax.Array, weights: jax.Array) -> JerkSummary:
    """:func:`jerk_measures` as a :class:`~jaxpallet.records.JerkSummary`."""
    return summary_of(*jerk_measures(jerk, weights))


def summary_of(peak: jax.Array, rms: jax.Array) -> JerkSummary:
    """A :class:`~jaxpallet.records.JerkSummary` from the arrays of :func:`jerk_measures`."""
    return JerkSummary(peak=tuple(float(x) for x in np.asarray(peak)), rms=tuple(float(x) for x in np.asarray(rms)))
