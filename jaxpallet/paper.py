"""Figures the paper publishes, for side-by-side reports (not used by the model)."""

from __future__ import annotations

TABLE_16 = {
    # motion law: (total, dissipation, total per joint (waist, shoulder, elbow), dissipation per joint), J
    "M0=8": (917.54, 757.44, (698.76, 108.45, 110.33), (661.32, 75.466, 20.661)),
    "M0=600": (955.05, 790.54, (733.37, 111.16, 110.52), (696.36, 77.527, 16.646)),
    "3-4-5": (1055.9, 894.33, (841.11, 109.50, 105.34), (799.20, 77.210, 17.925)),
}
"""Table 16: energies of the M0 = 8 and M0 = 600 GA results and the 3-4-5 law."""

FIGURE_18_MINIMUM = (8, 917.5)
"""Figure 18: the GA's total energy is lowest at M0 = 8, 917.5 J."""
