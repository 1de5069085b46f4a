"""Plots: Bode diagrams, the paper's Figs. 3-8 and fit-versus-data.

Everything renders to bytes (PNG or SVG) without a display. Figures are plain
:class:`~matplotlib.figure.Figure` objects, not pyplot's: pyplot keeps global
state that threads serving requests at the same time would share (matplotlib's
guide "Embedding in a web application server").
"""

from __future__ import annotations

import io
from collections.abc import Mapping, Sequence
from typing import Any

import matplotlib

matplotlib.use("Agg")

import numpy as np
import numpy.typing as npt
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter, NullFormatter

from fitting import Measurement
from model import (
    StiffnessSweep,
    SuspensionParameters,
    TransmissibilitySweep,
    transmissibility,
    unwrapped_phase,
)

__all__ = [
    "bode_figure",
    "dynamic_stiffness_figure",
    "fit_figure",
    "render",
    "stiffness_sweep_figure",
    "transmissibility_sweep_figure",
]

_LABELS = {
    "alpha": r"$\alpha$",
    "beta1": r"$\beta_1$",
    "beta2": r"$\beta_2$",
    "xi1": r"$\xi_1$",
    "xi2": r"$\xi_2$",
}


def render(fig: Figure, fmt: str) -> bytes:
    """The figure as ``png`` or ``svg`` bytes."""
    buf = io.BytesIO()
    fig.savefig(buf, format=fmt, dpi=110, bbox_inches="tight")
    return buf.getvalue()


def bode_figure(
    frequency_hz: npt.ArrayLike,
    curves: Sequence[tuple[str, npt.ArrayLike]],
    *,
    title: str = "Transmissibility $H_z$ (car body / bogie)",
    data: tuple[npt.ArrayLike, npt.ArrayLike | None, npt.ArrayLike | None] | None = None,
    band: Mapping[str, npt.ArrayLike] | None = None,
) -> Figure:
    """Magnitude [dB] and phase [deg] against log frequency [Hz].

    Parameters
    ----------
    frequency_hz : array_like
        Frequencies of the curves [Hz].
    curves : sequence of (label, complex array)
        Complex transmissibilities to draw as lines.
    title : str
        Figure title.
    data : (frequency_hz, magnitude, phase_deg), optional
        Measured points to draw as markers (phase may be None).
    band : mapping, optional
        A 95 % band to shade at ``frequency_hz``: ``magnitude_db_low``,
        ``magnitude_db_high`` [dB], ``phase_deg_low``, ``phase_deg_high`` [deg].
    """
    f = np.asarray(frequency_hz, dtype=float)
    fig = Figure(figsize=(7.0, 5.5))
    ax_m, ax_p = fig.subplots(2, 1, sharex=True)
    if band is not None:
        ax_m.fill_between(f, band["magnitude_db_low"], band["magnitude_db_high"],
                          color="C0", alpha=0.2, lw=0, label="95 % band")  # fmt: skip
        ax_p.fill_between(f, band["phase_deg_low"], band["phase_deg_high"], color="C0",
                          alpha=0.2, lw=0)  # fmt: skip
    if data is not None:
        fd = np.asarray(data[0], dtype=float)
        if data[1] is not None:
            ax_m.semilogx(
                fd,
                20 * np.log10(np.asarray(data[1], float)),
                ".",
                ms=3,
                color="0.4",
                label="measured",
            )
        if data[2] is not None:
            ax_p.semilogx(fd, np.asarray(data[2], float), ".", ms=3, color="0.4")
    styles = ("-", "--", ":", "-.")
    for i, (label, h) in enumerate(curves):
        hc = np.asarray(h, dtype=complex)
        ls = styles[i % len(styles)]
        ax_m.semilogx(f, 20 * np.log10(np.abs(hc)), ls, label=label)
        ax_p.semilogx(f, np.degrees(unwrapped_phase(hc)), ls, label=label)
    ax_m.set_ylabel("|H| [dB]")
    ax_p.set_ylabel("phase [deg]")
    ax_p.set_xlabel("frequency [Hz]")
    ax_m.set_title(title)
    for ax in (ax_m, ax_p):
        ax.grid(True, which="both", alpha=0.3)
    ax_m.legend(fontsize=8)
    fig.tight_layout()
    return fig


def dynamic_stiffness_figure(frequency_hz: npt.ArrayLike, stiffness: npt.ArrayLike) -> Figure:
    """Modulus [N/m] and loss angle [deg] of a complex dynamic stiffness against frequency [Hz].

    Parameters
    ----------
    frequency_hz : array_like
        Frequencies [Hz].
    stiffness : array_like of complex
        Dynamic stiffness ``k K(j lambda)`` [N/m].
    """
    f = np.asarray(frequency_hz, dtype=float)
    k = np.asarray(stiffness, dtype=complex)
    fig = Figure(figsize=(7.0, 5.5))
    ax_m, ax_p = fig.subplots(2, 1, sharex=True)
    ax_m.plot(f, np.abs(k))
    ax_p.plot(f, np.degrees(np.angle(k)))
    if np.all(f > 0):
        ax_m.set_xscale("log")
    ax_m.set_ylabel("|k K| [N/m]")
    ax_p.set_ylabel("loss angle [deg]")
    ax_p.set_xlabel("frequency [Hz]")
    ax_m.set_title("Dynamic stiffness between bogie and body")
    for ax in (ax_m, ax_p):
        ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    return fig


def stiffness_sweep_figure(sweep: StiffnessSweep, *, figure_number: int | None = None) -> Figure:
    """``k_e / k`` against the swept parameter (the paper's Figs. 3-5)."""
    fig = Figure(figsize=(6.0, 4.0))
    ax = fig.subplots()
    ax.plot(sweep.values, sweep.stiffness_ratio)
    name = _LABELS.get(sweep.parameter, sweep.parameter)
    ax.set_xlabel(f"{name} [-]")
    ax.set_ylabel(r"$k_e / k$ [-]")
    prefix = f"Fig. {figure_number}: " if figure_number else ""
    ax.set_title(f"{prefix}influence of {name} on the equivalent stiffness")
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    return fig


def transmissibility_sweep_figure(
    sweep: TransmissibilitySweep, *, figure_number: int | None = None
) -> Figure:
    """``|H_z|`` curves for several values of one parameter (the paper's Figs. 6-8)."""
    fig = Figure(figsize=(6.0, 4.0))
    ax = fig.subplots()
    name = _LABELS.get(sweep.parameter, sweep.parameter)
    for value, h in zip(sweep.values, sweep.transmissibility, strict=True):
        ax.plot(sweep.frequency_hz, np.abs(h), label=f"{name} = {value:g}")
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel(r"$|H_z|$ [-]")
    prefix = f"Fig. {figure_number}: " if figure_number else ""
    ax.set_title(f"{prefix}influence of {name} on the transmissibility")
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    return fig


#: Plain-text symbols: mathtext costs a parse per label, and fit plots are drawn per request.
_SYMBOLS = {"alpha": "α", "beta1": "β1", "beta2": "β2", "xi1": "ξ1", "xi2": "ξ2"}


def _solution_label(name: str, params: SuspensionParameters) -> str:
    values = ", ".join(f"{_SYMBOLS[k]}={v:.3g}" for k, v in params.dimensionless().items())
    return f"{name}: {values}"


def fit_figure(
    measurement: Measurement,
    solutions: Sequence[tuple[str, SuspensionParameters]],
    *,
    band_hz: tuple[float | None, float | None] = (None, None),
    title: str = "Identified model against the measurement",
) -> Figure:
    """Measured ``H_z`` as markers, each solution's model as a line, and the residuals.

    Panels, against log frequency [Hz]: magnitude [dB]; phase [deg]; the
    magnitude residual ``20 log10(|H_meas| / |H_model|)`` [dB]; for complex
    data, the phase residual (wrapped) [deg]. Twins draw the same curve, so
    each solution has its own line style and the legend names its parameters.

    Parameters
    ----------
    measurement : Measurement
        The data fitted.
    solutions : sequence of (name, SuspensionParameters)
        The reported solution first, then the alternatives; ``name`` is shown
        in the legend before the parameter values.
    band_hz : (float or None, float or None)
        The band fitted [Hz]; the frequencies outside it are shaded.
    title : str
        Figure title.
    """
    f = measurement.frequency_hz
    dense = np.geomspace(f.min(), f.max(), 400) if f.size > 1 else f
    has_phase = measurement.phase_rad is not None
    rows = 4 if has_phase else 3
    fig = Figure(figsize=(7.5, 8.5 if has_phase else 7.0))
    axes = fig.subplots(
        rows, 1, sharex=True, gridspec_kw={"height_ratios": [3, 2, 1.2, 1.2][:rows]}
    )
    ax_m, ax_p, ax_rm = axes[0], axes[1], axes[2]
    data_db = 20.0 * np.log10(measurement.magnitude)
    marker = {"marker": "o", "ls": "none", "ms": 3.5, "mfc": "none", "mec": "0.45", "mew": 0.7}
    ax_m.semilogx(f, data_db, label="measured", **marker)
    if has_phase:
        assert measurement.phase_rad is not None
        ax_p.semilogx(f, np.degrees(measurement.phase_rad), **marker)
    else:
        ax_p.text(0.02, 0.08, "phase not measured", transform=ax_p.transAxes, fontsize=8)
    styles = ("-", "--", ":", "-.")
    for i, (name, params) in enumerate(solutions):
        line = {"color": f"C{i}", "ls": styles[i % len(styles)], "lw": max(2.0 - 0.5 * i, 0.8)}
        h = transmissibility(params, dense)
        label = _solution_label(name, params)
        ax_m.semilogx(dense, 20.0 * np.log10(np.abs(h)), label=label, zorder=3, **line)
        ax_p.semilogx(dense, np.degrees(unwrapped_phase(h)), zorder=3, **line)
        h_at = transmissibility(params, f)
        dots = {"color": f"C{i}", "marker": ".+x1"[i % 4], "ls": "none", "ms": 3.5}
        ax_rm.semilogx(f, 20.0 * np.log10(measurement.magnitude / np.abs(h_at)), **dots)
        if has_phase:
            assert measurement.phase_rad is not None
            wrapped = np.angle(np.exp(1j * (measurement.phase_rad - np.angle(h_at))))
            axes[3].semilogx(f, np.degrees(wrapped), **dots)
    _dress_fit_axes(axes, f, band_hz, title, has_phase)
    ax_m.legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    return fig


def _dress_fit_axes(
    axes: Sequence[Any],
    f: npt.NDArray[np.float64],
    band_hz: tuple[float | None, float | None],
    title: str,
    has_phase: bool,
) -> None:
    """Labels, grids, zero lines, the shading outside the fitted band and plain tick labels."""
    ax_m, ax_p, ax_rm = axes[0], axes[1], axes[2]
    ax_m.set_ylabel("|H| [dB]")
    ax_p.set_ylabel("phase [deg]")
    ax_rm.set_ylabel("residual |H| [dB]")
    if has_phase:
        axes[3].set_ylabel("residual phase [deg]")
    axes[-1].set_xlabel("frequency [Hz]")
    ax_m.set_title(title)
    for ax in axes:
        ax.grid(True, which="both", alpha=0.3)
    for ax in axes[2:]:
        ax.axhline(0.0, color="0.2", lw=0.6)
    low, high = band_hz
    outside = [
        (a, b)
        for a, b in ((f.min(), low), (high, f.max()))
        if a is not None and b is not None and a < b
    ]
    for ax in axes:
        for j, (a, b) in enumerate(outside):
            shade_label = "not fitted" if ax is ax_m and j == 0 else None
            ax.axvspan(a, b, color="0.9", zorder=0, label=shade_label)
    # Plain "0.1, 1, 10" tick labels instead of mathtext powers of ten: as clear, and drawn
    # several times faster; the minor ticks are labelled only when no decade is in view.
    plain = FuncFormatter(lambda v, _: f"{v:g}")
    axes[-1].xaxis.set_major_formatter(plain)
    few_decades = f.size > 0 and np.floor(np.log10(f.max())) == np.floor(np.log10(f.min()))
    axes[-1].xaxis.set_minor_formatter(plain if few_decades else NullFormatter())
