"""matplotlib without a display, and figures saved atomically."""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

from jaxpallet.io.files import atomic_write


def pyplot() -> Any:
    """matplotlib.pyplot on the non-interactive Agg backend (no display needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig: Any, path: Path, dpi: int = 110) -> Path:
    """Lay out, save (through :func:`~jaxpallet.io.files.atomic_write`) and close a figure."""
    plt = pyplot()
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, dpi=dpi, format=Path(path).suffix.lstrip(".") or "png")
    plt.close(fig)
    return atomic_write(Path(path), buf.getvalue())
