"""Regenerate docs/figures/ (the paper's Figs. 3-8 and a nominal Bode plot).

Usage: python scripts/make_figures.py docs/figures
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from model import (
    PAPER_FIGURES,
    SuspensionParameters,
    stiffness_sweep,
    transmissibility,
    transmissibility_sweep,
    twin,
)
from service.plots import (
    bode_figure,
    render,
    stiffness_sweep_figure,
    transmissibility_sweep_figure,
)


def main(out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    freq = np.linspace(0.05, 5.0, 600)
    for number, name, kind, values in PAPER_FIGURES:
        if kind == "stiffness":
            fig = stiffness_sweep_figure(stiffness_sweep(name, values), figure_number=number)
        else:
            fig = transmissibility_sweep_figure(
                transmissibility_sweep(name, values, freq), figure_number=number
            )
        path = out / f"fig{number}_{name}_{kind}.png"
        path.write_bytes(render(fig, "png"))
        print(path)
    nominal = SuspensionParameters()
    other = twin(nominal)
    f = np.geomspace(0.05, 20, 400)
    curves = [("nominal set", transmissibility(nominal, f))]
    if other is not None:
        curves.append(("its twin (identical)", transmissibility(other, f)))
    path = out / "bode_nominal.png"
    path.write_bytes(render(bode_figure(f, curves), "png"))
    print(path)


if __name__ == "__main__":
    main(Path(sys.argv[1] if len(sys.argv) > 1 else "docs/figures"))
