"""granflow: DEM parameter sweeps of granular flows down rough, vibrated inclines.

``granflow.open_dataset(path)`` opens any of its datasets selectable by value
(:func:`granflow.reduce.datasets.open_dataset`).
"""

from __future__ import annotations

from typing import Any

__version__ = "0.1.0"

__all__ = ["__version__", "open_dataset"]


def __getattr__(name: str) -> Any:
    """``open_dataset``, imported when first asked for (``import granflow`` stays light)."""
    if name == "open_dataset":
        from granflow.reduce.datasets import open_dataset

        return open_dataset
    raise AttributeError(f"module 'granflow' has no attribute {name!r}")
