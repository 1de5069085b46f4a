"""UFF 58 type 5 written to the dataset's layout, read back by pyuff and by our reader."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pyuff

from fitting import read_measurement
from fitting.uff_writer import write_uff
from model import SuspensionParameters, transmissibility

F = np.geomspace(0.1, 10.0, 200)
H = transmissibility(SuspensionParameters(), F)


def test_pyuff_reads_the_transmissibility_and_its_coherence(tmp_path: Path) -> None:
    path = tmp_path / "out.uff"
    path.write_bytes(write_uff(F, H, description="x" * 100, coherence=np.full(F.size, 0.9)))
    h, c = pyuff.UFF(str(path)).read_sets()
    assert (h["func_type"], h["rsp_node"], h["rsp_dir"], h["ref_node"]) == (5, 2, 3, 1)
    assert h["abscissa_axis_units_lab"] == "Hz" and h["ordinate_axis_units_lab"] == "m"
    np.testing.assert_allclose(h["data"], H, rtol=1e-10)
    np.testing.assert_allclose(h["x"], F, rtol=1e-7)  # eight significant digits
    assert h["id1"] == "x" * 80
    assert c["func_type"] == 6
    np.testing.assert_allclose(c["data"], 0.9)


def test_our_reader_reads_it_back() -> None:
    m = read_measurement(write_uff(F, H, coherence=np.linspace(0.5, 0.99, F.size)))
    np.testing.assert_allclose(m.complex_values, H, rtol=1e-10)
    np.testing.assert_allclose(m.coherence, np.linspace(0.5, 0.99, F.size), rtol=1e-10)
    lone = read_measurement(write_uff(F[::2], H[::2]))
    assert lone.n_points == 100 and lone.coherence is None


def test_a_description_with_line_breaks_is_kept_on_its_line() -> None:
    raw = write_uff(F, H, description="tare\ncase\r2 é")
    assert raw.split(b"\n")[2].rstrip() == b"tare case 2"  # printable ASCII only
    assert read_measurement(raw).n_points == F.size
