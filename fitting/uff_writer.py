"""A transmissibility written as a Universal File Format dataset 58 file (function type 5).

pyuff does not write function type 5; :func:`write_uff` writes the record to
the dataset's layout itself: ASCII, complex double precision, uneven abscissa
(``E13.5,2E20.12`` per point; a frequency is positive, so its 13 columns
hold eight significant digits, ``1.2345678E+00``, which a fixed-column reader
takes as it takes ``E13.5``), the abscissa a frequency in Hz (specific data type
18), ordinate and denominator displacements in m (type 8): a dimensionless
ratio. The response is the body (node 2, +Z), the reference the bogie (node 1,
+Z). With a coherence, a second record (type 6, real, ``2(E13.5,E20.12)``) of
the same response and reference follows. pyuff and :mod:`fitting.uff_reader`
read the file back (tested).
"""

from __future__ import annotations

import datetime as dt
import re

import numpy as np
import numpy.typing as npt

__all__ = ["BODY_NODE", "BOGIE_NODE", "UFF_MEDIA_TYPE", "write_uff"]

#: The media type of a UFF answer.
UFF_MEDIA_TYPE = "application/x-uff"
#: The nodes written: the body's response over the bogie's reference, both +Z (3).
BODY_NODE, BOGIE_NODE = 2, 1


#: Records 9 and 10 (ordinate, denominator): specific data type, length exponent, labels.
_DISPLACEMENT = (8, 1, "Displacement", "m")
_COHERENCE = (0, 0, "Coherence", "NONE")
_UNUSED = (0, 0, "NONE", "NONE")


def _axis(specific: int, length_exponent: int, label: str, unit: str) -> str:
    """Records 8 to 11: ``Format(I10,3I5,2(1X,20A1))``."""
    return f"{specific:10d}{length_exponent:5d}{0:5d}{0:5d} {label:<20.20} {unit:<20.20}\n"


def _text(line: str) -> str:
    """An ID line as the format holds it: one line of printable ASCII."""
    return re.sub(r"[^\x20-\x7e]", " ", line)


def _record(
    func_type: int,
    description: str,
    f: npt.NDArray[np.float64],
    rows: list[str],
    axes: tuple[tuple[int, int, str, str], tuple[int, int, str, str]],
) -> str:
    """One record: ``rows`` of values after the header of a ``func_type`` function."""
    stamp = dt.datetime.now(dt.UTC).strftime("%d-%b-%y %H:%M:%S")
    data_type = 6 if func_type == 5 else 4  # complex or real, double precision
    return "".join(
        [
            f"{-1:6d}\n{58:6d}\n",
            f"{_text(description):<80.80}\n{'airspring-id':<80}\n{stamp:<80}\n",
            f"{'NONE':<80}\n{'NONE':<80}\n",
            # Record 6: Format(2(I5,I10),2(1X,10A1,I10,I4)), the DOFs
            f"{func_type:5d}{1:10d}{1:5d}{0:10d} {'body':<10}{BODY_NODE:10d}{3:4d}"
            f" {'bogie':<10}{BOGIE_NODE:10d}{3:4d}\n",
            # Record 7: Format(3I10,3E13.5): data type, points, uneven, (min, step, z)
            f"{data_type:10d}{f.size:10d}{0:10d}{0.0:13.5E}{0.0:13.5E}{0.0:13.5E}\n",
            _axis(18, 0, "Frequency", "Hz"),
            _axis(*axes[0]),
            _axis(*axes[1]),
            _axis(*_UNUSED),
            *rows,
            f"{-1:6d}\n",
        ]
    )


def write_uff(
    frequency_hz: npt.ArrayLike,
    values: npt.ArrayLike,
    *,
    description: str = "Transmissibility H_z",
    coherence: npt.ArrayLike | None = None,
) -> bytes:
    """A UFF 58 file of a transmissibility, with its coherence when given.

    Parameters
    ----------
    frequency_hz : array_like
        Frequencies [Hz], positive.
    values : array_like
        Complex ``H_z`` [-] (``exp(j omega t)`` convention).
    description : str
        ID line 1 of the records (80 characters at most are kept).
    coherence : array_like, optional
        Coherence [-] at the same frequencies.

    Returns
    -------
    bytes
        The file, ASCII.
    """
    f = np.asarray(frequency_hz, dtype=np.float64)
    h = np.asarray(values, dtype=np.complex128)
    rows = [f"{x:13.7E}{v.real:20.11E}{v.imag:20.11E}\n" for x, v in zip(f, h, strict=True)]
    text = _record(5, description, f, rows, (_DISPLACEMENT, _DISPLACEMENT))
    if coherence is not None:
        c = np.asarray(coherence, dtype=np.float64)
        pairs = [f"{x:13.7E}{v:20.11E}" for x, v in zip(f, c, strict=True)]
        rows = ["".join(pairs[i : i + 2]) + "\n" for i in range(0, len(pairs), 2)]
        text += _record(6, f"Coherence of {description}", f, rows, (_COHERENCE, _UNUSED))
    return text.encode("ascii", errors="replace")
