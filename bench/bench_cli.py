"""Start-up time of the ``airspring`` command as whole processes (target: <= 0.4 s median).

Usage: python bench/bench_cli.py [--runs 10]   (or: make bench)

Each command is run ``--runs`` times as a fresh process (the console script of
this environment); the median and the slowest wall times are printed. The
baseline in the same run is ``python -c pass``, the interpreter alone, and
``python -c "import fitting, service.app"``, what every command cost when the
command line imported the numerics and the web first.
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

COMMANDS = {
    "python -c pass (interpreter alone)": [sys.executable, "-c", "pass"],
    "python -c 'import fitting, service.app' (the eager imports)": [
        sys.executable,
        "-c",
        "import fitting, service.app",
    ],
    "airspring --version": ["{airspring}", "--version"],
    "airspring --help": ["{airspring}", "--help"],
    "airspring fit --help": ["{airspring}", "fit", "--help"],
}


def wall_times(argv: list[str], runs: int) -> list[float]:
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        subprocess.run(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
        times.append(time.perf_counter() - start)
    return times


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=10)
    args = parser.parse_args()
    airspring = shutil.which("airspring", path=str(Path(sys.executable).parent))
    if airspring is None:
        raise SystemExit("no airspring console script beside this python: make install")
    print(f"{'command':62s} {'median [s]':>10s} {'max [s]':>8s}  ({args.runs} runs each)")
    for label, argv in COMMANDS.items():
        times = wall_times([a.format(airspring=airspring) for a in argv], args.runs)
        print(f"{label:62s} {statistics.median(times):10.3f} {max(times):8.3f}")


if __name__ == "__main__":
    main()
