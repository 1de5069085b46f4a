"""UFF dataset 58 files for the tests, written by pyuff (and edited where pyuff cannot)."""

from __future__ import annotations

import gc
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pyuff


def pyuff_record(
    data: np.ndarray,
    x: np.ndarray,
    *,
    func_type: int = 4,
    rsp: tuple[int, int] = (2, 3),
    ref: tuple[int, int] = (1, 3),
    units: tuple[str, str] = ("m", "m"),
    specific: tuple[int, int] = (8, 8),
    abscissa: tuple[int, str] = (18, "Hz"),
    even: bool = False,
    binary: bool = False,
    double: bool = True,
    name: str = "FRF",
) -> dict[str, Any]:
    """The dictionary pyuff writes as one dataset 58 record."""
    cplx = np.iscomplexobj(data)
    dset = pyuff.prepare_58(
        binary=int(binary), func_type=func_type, id1=name, rsp_node=rsp[0], rsp_dir=rsp[1],
        ref_node=ref[0], ref_dir=ref[1], ord_data_type=6 if cplx else 4, data=data, x=x,
        abscissa_spacing=int(even), abscissa_min=float(x[0]),
        abscissa_inc=float(x[1] - x[0]) if even else 0.0, num_pts=len(x),
        abscissa_spec_data_type=abscissa[0], abscissa_axis_units_lab=abscissa[1],
        ordinate_spec_data_type=specific[0], ordinate_axis_units_lab=units[0],
        orddenom_spec_data_type=specific[1], orddenom_axis_units_lab=units[1],
    )  # fmt: skip
    if not double:
        dset["ord_data_type"] = 5 if cplx else 2
    return dset


def write_pyuff(path: Path, *records: dict[str, Any], double: bool = True) -> bytes:
    """The bytes of a file pyuff writes with ``records`` (mode "add": "overwrite"
    truncates a binary record)."""
    uff = pyuff.UFF(str(path))
    with warnings.catch_warnings():  # pyuff leaves a file of a binary record open
        warnings.simplefilter("ignore", ResourceWarning)
        for record in records:
            uff.write_sets(record, mode="add", force_double=double)
        gc.collect()
    return path.read_bytes()


def as_transmissibility(data: bytes) -> bytes:
    """A pyuff file of FRFs (type 4) turned into transmissibilities (type 5), which pyuff
    does not write: the function type is the first field of record 6."""
    lines = data.split(b"\n")
    for i, line in enumerate(lines):
        if line.strip() == b"58" and i + 7 < len(lines) and lines[i + 6][:5] == b"    4":
            lines[i + 6] = b"    5" + lines[i + 6][5:]
    return b"\n".join(lines)
