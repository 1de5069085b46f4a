"""The figure of a load-case fit: one Bode panel per case, data and fit, and the constants."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from matplotlib.figure import Figure

from fitting import Measurement
from model import SuspensionParameters, transmissibility, unwrapped_phase

__all__ = ["load_case_figure"]

#: Cases side by side in one row of panels.
_COLUMNS = 3


def _panel(fig: Figure, spec: object, label: str, m: Measurement, p: SuspensionParameters) -> None:
    """Magnitude over phase of one case: the data as markers, the fit as a line."""
    ax_m, ax_p = spec.subgridspec(2, 1, hspace=0.05).subplots(sharex=True)  # type: ignore[attr-defined]
    f = m.frequency_hz
    dense = np.geomspace(f.min(), f.max(), 300) if f.size > 1 else f
    h = transmissibility(p, dense)
    marker = {"marker": "o", "ls": "none", "ms": 3.0, "mfc": "none", "mec": "0.45", "mew": 0.6}
    ax_m.semilogx(f, 20.0 * np.log10(m.magnitude), label="measured", **marker)
    ax_m.semilogx(dense, 20.0 * np.log10(np.abs(h)), color="C0", lw=1.6, label="fit")
    if m.phase_rad is not None:
        ax_p.semilogx(f, np.degrees(m.phase_rad), **marker)
    else:
        ax_p.text(0.02, 0.08, "phase not measured", transform=ax_p.transAxes, fontsize=7)
    ax_p.semilogx(dense, np.degrees(unwrapped_phase(h)), color="C0", lw=1.6)
    ax_m.set_title(f"{label}: m {p.mass:.4g} kg, k {p.stiffness:.4g} N/m", fontsize=9)
    ax_m.set_ylabel("|H| [dB]", fontsize=8)
    ax_p.set_ylabel("phase [deg]", fontsize=8)
    ax_p.set_xlabel("frequency [Hz]", fontsize=8)
    for ax in (ax_m, ax_p):
        ax.grid(True, which="both", alpha=0.3)
        ax.tick_params(labelsize=7)
    ax_m.legend(fontsize=7, loc="lower left")


def load_case_figure(
    panels: Sequence[tuple[str, Measurement, SuspensionParameters]],
    table: Sequence[tuple[str, str]],
    *,
    title: str,
) -> Figure:
    """Each case's measured ``H_z`` and fitted model, then the constants as a table.

    Parameters
    ----------
    panels : sequence of (label, Measurement, SuspensionParameters)
        Each case: its name, its data and its fitted model at its load.
    table : sequence of (str, str)
        The constants: name and estimate (value, stderr, 95 % interval) as text.
    title : str
        Figure title.
    """
    columns = min(len(panels), _COLUMNS)
    rows = math.ceil(len(panels) / columns)
    fig = Figure(figsize=(4.4 * columns, 4.6 * rows + 2.2))
    grid = fig.add_gridspec(rows + 1, columns, height_ratios=[4.6] * rows + [2.2])
    for i, (label, measurement, params) in enumerate(panels):
        _panel(fig, grid[i // columns, i % columns], label, measurement, params)
    ax_t = fig.add_subplot(grid[rows, :])
    ax_t.axis("off")
    cells = ax_t.table(cellText=[list(row) for row in table], colLabels=["constant", "estimate"],
                       loc="center", cellLoc="left")  # fmt: skip
    cells.auto_set_font_size(False)
    cells.set_fontsize(8)
    cells.auto_set_column_width([0, 1])
    fig.suptitle(title, fontsize=10)
    return fig
