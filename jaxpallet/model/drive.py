"""Drive-level energy accounting: what the motion costs at the drives' DC bus.

The paper's energy (eq 54) counts every joint's |P| and returns nothing from braking: each
joint pays for its motor's power whether it drives or brakes. Real drives share a DC bus,
so three accountings are reported side by side (``energy:`` in the root config):

- ``paper``: E = Σ_i ∫ (|P_mech,i| + P_cu,i) dt (eq 54), braking paid for;
- ``shared_bus``: joints on one DC bus, the braking power of one feeds the others and the
  surplus is burnt in the brake resistor: E_bus = ∫ max(P_bus, 0) dt with
  P_bus = Σ_i (P_mech,i + P_cu,i), P_mech,i = τ_i θ̇_i signed;
- ``regenerative``: a regenerative supply returns the bus surplus to the grid with
  efficiency η: E_regen = E_bus − η ∫ max(−P_bus, 0) dt.

Also the brake-resistor energy ∫ max(−P_bus, 0) dt and the peak bus power. Always
E_regen <= E_bus <= E_paper; they agree when every joint motors throughout.
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp

from jaxpallet.model.energy import Power, energy_from_power, smooth_abs
from jaxpallet.model.joints import Joints
from jaxpallet.motion.grid import TimeGrid
from jaxpallet.records import DriveEnergy
from jaxpallet.spec import Choice, Maybe, Real, field

ACCOUNTINGS = ("paper", "shared_bus", "regenerative")


@dataclasses.dataclass(frozen=True)
class EnergySpec:
    """The root config's ``energy:`` block.

    Attributes:
      accounting: the energy tables lead with (and reductions compare): ``paper``,
        ``shared_bus`` or ``regenerative``. Every result reports all three.
      objective: what a search minimises (None: the accounting).
      efficiency: η of the regenerative supply, in [0, 1].
    """

    SETTING = "energy setting"

    accounting: str = field("paper", rule=Choice(ACCOUNTINGS))
    objective: str | None = field(None, rule=Maybe(Choice(ACCOUNTINGS)))
    efficiency: float = field(0.9, rule=Real(min=0.0, max=1.0))

    @property
    def minimised(self) -> str:
        """The accounting a search minimises."""
        return self.objective or self.accounting


PAPER = EnergySpec()
"""The paper's accounting, minimised."""


def bus_power(p: Power) -> jax.Array:
    """P_bus = Σ_i (P_mech,i + P_cu,i), signed, W: p fields (..., N, 3) → (..., N)."""
    return jnp.sum(p.shaft + p.copper, axis=-1)


def motoring(bus: jax.Array, width: jax.Array | float | None = None) -> jax.Array:
    """max(P_bus, 0), W: what the supply delivers; ``width`` (W) smooths it as
    (x + √(x² + w²) − w) / 2 for gradient-based search."""
    return 0.5 * (bus + smooth_abs(bus, width))


def objective_power(
    objective: str, p: dict[str, Joints], efficiency: jax.Array | float, width: jax.Array | float | None = None
) -> jax.Array:
    """The power whose integral is the energy ``objective`` minimises (an accounting of
    :data:`ACCOUNTINGS`), W, at one sample, from :func:`~jaxpallet.model.energy.power_terms`:
    paper Σ (P_mech + P_cu); shared_bus max(P_bus, 0); regenerative
    max(P_bus, 0) − η max(−P_bus, 0)."""
    if objective == "paper":
        return sum(p["mechanical"]) + sum(p["copper"])
    bus = sum(p["shaft"]) + sum(p["copper"])
    supplied = motoring(bus, width)
    if objective == "shared_bus":
        return supplied
    return supplied - efficiency * (supplied - bus)


def drive_energy(
    grid: TimeGrid, p: Power, efficiency: jax.Array | float, width: jax.Array | float | None = None, mask: jax.Array | None = None
) -> DriveEnergy:
    """The three accountings of a power series (N, 3) on a grid. ``width`` (W) smooths
    max(x, 0) as (x + √(x² + w²) − w) / 2 for gradient-based search; ``mask`` (N,): the
    samples the peak bus power is taken over (None: all; the integrals follow the grid's
    weights)."""
    bus = bus_power(p)
    supplied = motoring(bus, width)
    braking = supplied - bus  # max(−P_bus, 0)
    e_bus, e_brake = grid.integrate(supplied), grid.integrate(braking)
    return DriveEnergy(
        paper=jnp.sum(energy_from_power(grid, p).total),
        shared_bus=e_bus,
        regenerative=e_bus - efficiency * e_brake,
        brake=e_brake,
        peak_bus=jnp.max(bus) if mask is None else jnp.max(jnp.where(mask, bus, -jnp.inf)),
        efficiency=jnp.asarray(efficiency, dtype=bus.dtype),
    )
