"""Identification of the suspension parameters from measured transmissibility."""

from __future__ import annotations

__all__: list[str] = []
