"""airspring example --cases and airspring fit-cases: a load campaign from the command line."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from service.cli import app
from tests.service.server import Server

runner = CliRunner()


@pytest.fixture(scope="module")
def campaign(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("campaign")
    done = runner.invoke(app, ["example", "--cases", str(folder)])
    assert done.exit_code == 0, done.output
    return folder / "manifest.csv"


def test_the_example_campaign_has_its_files(campaign: Path) -> None:
    names = {p.name for p in campaign.parent.iterdir()}
    assert names == {"tare.csv", "half.csv", "laden.csv", "manifest.csv", "truth.json"}
    assert campaign.read_text().splitlines()[0] == "file,mass,gauge_pressure_pa,label"


def test_fit_cases_finds_the_truth_within_its_intervals(campaign: Path) -> None:
    done = runner.invoke(app, ["fit-cases", str(campaign), "--json"])
    assert done.exit_code == 0, done.output
    result = json.loads(done.stdout)
    truth = json.loads((campaign.parent / "truth.json").read_text())
    for name, value in truth.items():
        low, high = result["constants"][name]["ci95"]
        assert low <= value <= high, name
    table = runner.invoke(app, ["fit-cases", str(campaign)]).stdout
    assert "rubber_stiffness_n_per_m" in table and "laden" in table


def test_a_manifest_without_a_column_is_one_error_line(tmp_path: Path) -> None:
    manifest = tmp_path / "manifest.csv"
    manifest.write_text("file,mass,label\nx.csv,9600,laden\n")
    done = runner.invoke(app, ["fit-cases", str(manifest)])
    assert done.exit_code == 1
    assert done.stderr.strip() == "error: row 1: the header lacks gauge_pressure_pa"


def test_a_bad_mass_names_the_line_and_column(campaign: Path, tmp_path: Path) -> None:
    lines = campaign.read_text().splitlines()
    lines[2] = lines[2].replace("7800", "heavy")
    manifest = campaign.parent / "bad.csv"
    manifest.write_text("\n".join(lines) + "\n")
    done = runner.invoke(app, ["fit-cases", str(manifest)])
    assert done.exit_code == 1
    assert "row 3, column 'mass'" in done.stderr


def test_one_load_only_is_refused_saying_what_to_add(campaign: Path) -> None:
    lines = campaign.read_text().splitlines()
    manifest = campaign.parent / "one.csv"
    manifest.write_text("\n".join(lines[:2]) + "\n")
    done = runner.invoke(app, ["fit-cases", str(manifest)])
    assert done.exit_code == 1 and "another gauge pressure" in done.stderr


def test_with_url_the_service_gives_what_local_gives(
    campaign: Path, server: Server, tmp_path: Path
) -> None:
    args = ["fit-cases", str(campaign), "--json", "--intervals", "wald"]
    here = json.loads(runner.invoke(app, [*args, "--plot", str(tmp_path / "here.png")]).stdout)
    there_plot = tmp_path / "there.svg"
    remote = runner.invoke(
        app, [*args, "--url", server.url, "--api-key", server.key, "--plot", str(there_plot)]
    )
    assert remote.exit_code == 0, remote.output
    there = json.loads(remote.stdout)
    for name, est in here["constants"].items():
        assert there["constants"][name]["value"] == pytest.approx(est["value"], rel=1e-6)
    assert (tmp_path / "here.png").read_bytes().startswith(b"\x89PNG")
    svg = there_plot.read_text()
    assert svg.lstrip().startswith("<") and "bag_stiffness_per_pa_m" in svg


def test_a_manifest_in_another_encoding_or_with_a_repeated_column_is_one_error(
    tmp_path: Path,
) -> None:
    latin = tmp_path / "latin.csv"
    latin.write_bytes(
        "file,mass,gauge_pressure_pa,label\nx.csv,9600,4e5,l\u00e4den\n".encode("latin-1")
    )
    done = runner.invoke(app, ["fit-cases", str(latin)])
    assert done.exit_code == 1 and "UTF-8" in done.stderr
    twice = tmp_path / "twice.csv"
    twice.write_text("file,mass,mass,gauge_pressure_pa\nx.csv,9600,9,4e5\n")
    done = runner.invoke(app, ["fit-cases", str(twice)])
    assert done.exit_code == 1 and "mass twice" in done.stderr


def test_fixed_and_per_case_constants_from_the_command_line(campaign: Path) -> None:
    args = ["fit-cases", str(campaign), "--intervals", "wald", "--fix", "area_slope_m=0.3",
            "--sharing", "rubber_stiffness_n_per_m=per_case"]  # fmt: skip
    done = runner.invoke(app, args)
    assert done.exit_code == 0, done.output
    assert "area_slope_m                   0.3          (fixed)" in done.stdout
    assert done.stdout.count("rubber_stiffness_n_per_m       ") == 3  # one line per case
    result = json.loads(runner.invoke(app, [*args, "--json"]).stdout)
    assert result["provenance"]["fixed"] == {"area_slope_m": 0.3}
    out = campaign.parent / "per_case.json"
    out.write_text(json.dumps(result))
    predict = runner.invoke(
        app, ["predict", "--constants", str(out), "--mass", "8000", "--pressure", "3e5"]
    )
    assert predict.exit_code == 1 and "fitted per case" in predict.stderr
    bad = runner.invoke(app, ["fit-cases", str(campaign), "--fix", "area_slope_m=x"])
    assert bad.exit_code == 2 and "'x' is not a number" in bad.output


def test_fit_cases_reads_a_case_of_time_records_with_its_rate(
    campaign: Path, tmp_path: Path
) -> None:
    import shutil

    from model.load_constants import parameters_at_load
    from service.load_case_example import CAMPAIGN, nominal_constants
    from service.time_record_example import write_records

    for name in ("tare.csv", "half.csv", "truth.json"):
        shutil.copy(campaign.parent / name, tmp_path / name)
    mass, pressure = CAMPAIGN["laden"]
    laden = parameters_at_load(nominal_constants(), mass=mass, gauge_pressure_pa=pressure)
    timed = write_records(tmp_path / "timed.csv", laden, seed=3).read_text().splitlines()
    bare = [",".join(line.split(",")[1:]) for line in timed if not line.startswith("#")]
    (tmp_path / "laden.csv").write_text("\n".join(["input [m],output [m]", *bare[1:]]) + "\n")
    manifest = tmp_path / "manifest.csv"
    manifest.write_text(campaign.read_text())
    args = ["fit-cases", str(manifest), "--json", "--intervals", "wald"]
    done = runner.invoke(app, [*args, "--sample-rate", "50"])
    assert done.exit_code == 0, done.output
    assert json.loads(done.stdout)["converged"]
    without = runner.invoke(app, args)
    assert without.exit_code == 1 and "time records without a time column" in without.stderr


def test_a_prior_and_a_time_budget_from_the_command_line(campaign: Path) -> None:
    truth = json.loads((campaign.parent / "truth.json").read_text())
    slope = truth["area_slope_m"]
    args = ["fit-cases", str(campaign), "--json", "--intervals", "wald"]
    done = runner.invoke(app, [*args, "--prior", f"area_slope_m={slope}:{slope / 1e4}"])
    assert done.exit_code == 0, done.output
    result = json.loads(done.stdout)
    assert result["provenance"]["priors"] == {"area_slope_m": [slope, slope / 1e4]}
    assert result["constants"]["area_slope_m"]["value"] == pytest.approx(slope, rel=1e-3)
    short = json.loads(runner.invoke(app, [*args, "--time-budget", "1e-4"]).stdout)
    assert not short["converged"] and short["provenance"]["time_budget_s"] == 1e-4
    bad = runner.invoke(app, [*args, "--prior", "area_slope_m=abc"])
    assert bad.exit_code == 2 and "give MEAN:SD" in bad.output
