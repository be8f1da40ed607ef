"""Figures and the task the paper publishes, for side-by-side reports (not used by the model)."""

from __future__ import annotations

import numpy as np

TABLE_16 = {
    # motion law: (total, dissipation, total per joint (waist, shoulder, elbow), dissipation per joint), J
    "M0=8": (917.54, 757.44, (698.76, 108.45, 110.33), (661.32, 75.466, 20.661)),
    "M0=600": (955.05, 790.54, (733.37, 111.16, 110.52), (696.36, 77.527, 16.646)),
    "3-4-5": (1055.9, 894.33, (841.11, 109.50, 105.34), (799.20, 77.210, 17.925)),
}
"""Table 16: energies of the M0 = 8 and M0 = 600 GA results and the 3-4-5 law."""

FIGURE_18_MINIMUM = (8, 917.5)
"""Figure 18: the GA's total energy is lowest at M0 = 8, 917.5 J."""

PAPER_TASK = {"start": (1.2, 1.8, 0.8, 0.0), "end": (-1.2, 1.2, 0.5, 0.0), "duration": 3.5, "payload": 0.0}
"""The paper's task (§2.4.1): S0 -> Sf (X, Y, Z, Φ in m and rad) in 3.5 s, rest to rest, no load."""


def is_paper_task(task) -> bool:
    """True when a task is the paper's (poses, duration and payload, to 1e-9): only then
    are the paper's own rows printed beside a result."""
    return all(np.allclose(np.asarray(getattr(task, k), dtype=float), v, rtol=0.0, atol=1e-9) for k, v in PAPER_TASK.items())
