"""HTTP API and command line of airspring-id."""

from __future__ import annotations

__all__: list[str] = []
