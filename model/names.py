"""The names of the model's parameters, importable without the numerics."""

from __future__ import annotations

__all__ = ["DIMENSIONLESS_NAMES"]

#: The five dimensionless parameters of the paper, in its order.
DIMENSIONLESS_NAMES: tuple[str, ...] = ("alpha", "beta1", "beta2", "xi1", "xi2")
