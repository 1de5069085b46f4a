"""A file of an air spring's constants for ``airspring predict --constants FILE``.

Two forms are read: a load-case result (``airspring fit-cases --json``, or the
answer of ``POST /v1/identify/load-cases``), whose constants are estimates and
whose ``correlation`` block, with the standard errors, gives the 95 % band; and
a plain object of the six constants by name (``truth.json`` of ``airspring
example --cases``). A result's ambient pressure and sharing modes (its
``provenance``) go with its constants: they say what the constants mean.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from model.errors import ParameterError
from model.load_constants import CONSTANT_NAMES

__all__ = ["read_constants_file"]


def _load(path: Path) -> Any:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ParameterError("constants", f"cannot read {path}: {exc.strerror}") from exc
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ParameterError("constants", f"{path} is not a JSON file: {exc}") from exc


def read_constants_file(path: Path) -> dict[str, Any]:
    """The request-body fields of a constants file: ``constants`` (and ``constants_uncertainty``).

    Parameters
    ----------
    path : Path
        A load-case result or an object of the six constants [their units].

    Raises
    ------
    ParameterError
        The file cannot be read, is not JSON, or lacks a constant (named).
    """
    doc = _load(path)
    if not isinstance(doc, dict):
        raise ParameterError("constants", f"{path} holds no object of constants")
    block = doc.get("constants", doc)
    if not isinstance(block, dict):
        raise ParameterError("constants", f"{path}: 'constants' is not an object")
    provenance = doc.get("provenance") if "constants" in doc else None
    provenance = provenance if isinstance(provenance, dict) else {}
    sharing = provenance.get("sharing")
    sharing = sharing if isinstance(sharing, dict) else {}
    per_case = [n for n, mode in sharing.items() if mode == "per_case"]
    if per_case:
        raise ParameterError(
            "constants",
            f"{path}: {', '.join(per_case)} was fitted per case and has no value at a new load; "
            "fit it shared, or give the constants of one case in a file of the six",
        )
    missing = [n for n in CONSTANT_NAMES if n not in block]
    if missing:
        raise ParameterError(
            "constants", f"{path} lacks {', '.join(missing)}; give all six: {list(CONSTANT_NAMES)}"
        )
    estimates = all(isinstance(block[n], dict) for n in CONSTANT_NAMES)
    if estimates and not all("value" in block[n] for n in CONSTANT_NAMES):
        raise ParameterError("constants", f"{path}: an estimate of a constant has no 'value'")
    body: dict[str, Any] = {
        "constants": {n: block[n]["value"] if estimates else block[n] for n in CONSTANT_NAMES}
    }
    if "ambient_pressure_pa" in provenance:  # the constants are relative to the fit's
        body["ambient_pressure_pa"] = provenance["ambient_pressure_pa"]
    scaled = {n: m for n, m in sharing.items() if m != "shared"}
    if scaled:
        body["sharing"] = scaled
    correlation = doc.get("correlation")
    if estimates and isinstance(correlation, dict):
        names = correlation.get("names") or []
        stderr = {n: block[n].get("stderr") for n in names if n in block}
        if None not in stderr.values():  # else a constant is not bounded: no band
            body["constants_uncertainty"] = {
                "stderr": stderr,
                "correlation": {"names": names, "matrix": correlation.get("matrix")},
            }
    return body
