"""Plots: Bode diagrams, the paper's Figs. 3-8 and fit-versus-data.

Everything renders to bytes (PNG or SVG) without a display. Figures are plain
:class:`~matplotlib.figure.Figure` objects, not pyplot's: pyplot keeps global
state that threads serving requests at the same time would share (matplotlib's
guide "Embedding in a web application server").
"""

from __future__ import annotations

import io
from collections.abc import Sequence

import matplotlib

matplotlib.use("Agg")

import numpy as np
import numpy.typing as npt
from matplotlib.figure import Figure

from model import StiffnessSweep, TransmissibilitySweep

__all__ = [
    "bode_figure",
    "dynamic_stiffness_figure",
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
    """
    f = np.asarray(frequency_hz, dtype=float)
    fig = Figure(figsize=(7.0, 5.5))
    ax_m, ax_p = fig.subplots(2, 1, sharex=True)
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
        ax_p.semilogx(f, np.degrees(np.unwrap(np.angle(hc))), ls, label=label)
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
