"""``airspring batch`` here and on a service, ``--resume``, and ``airspring fits``."""

from __future__ import annotations

import csv
import io
from pathlib import Path

import pytest

from tests.service.server import Server
from tests.service.stored import EXAMPLE, MASS, STIFFNESS
from tests.service.test_cli import assert_error, run

QUICK = '{"intervals": "wald", "max_starts": 16}'


def _summary(path: Path) -> list[dict[str, str]]:
    text = path.read_text()
    return list(csv.DictReader(line for line in io.StringIO(text) if not line.startswith("#")))


@pytest.fixture
def folder(tmp_path: Path) -> Path:
    good = EXAMPLE.read_bytes()
    runs = tmp_path / "runs"
    runs.mkdir()
    (runs / "a.csv").write_bytes(good)
    (runs / "b.csv").write_bytes(good.replace(b"\n0.1,", b"\n0.1000001,", 1))
    (runs / "c.csv").write_bytes(good.replace(b"\n0.2", b"\nx0.2", 1))
    (runs / ".hidden.csv").write_bytes(b"not a measurement")
    return runs


def test_a_folder_is_fitted_here_and_a_resume_fits_only_what_failed(
    folder: Path, tmp_path: Path
) -> None:
    out = tmp_path / "summary.csv"
    args = ["batch", str(folder), "--mass", str(MASS), "--stiffness", str(STIFFNESS),
            "--options", QUICK, "--workers", "2", "-o", str(out)]  # fmt: skip
    first = run(*args)
    assert first.exit_code == 0, first.stderr
    rows = _summary(out)
    assert [Path(r["file"]).name for r in rows] == ["a.csv", "b.csv", "c.csv"]
    assert [r["status"] for r in rows] == ["succeeded", "succeeded", "failed"]
    assert "row" in rows[2]["error"] or "line" in rows[2]["error"]
    assert float(rows[0]["alpha_ci95_low"]) < float(rows[0]["alpha"])
    (folder / "c.csv").write_bytes(EXAMPLE.read_bytes().replace(b"\n0.1,", b"\n0.1000002,", 1))
    again = run(*args, "--resume")
    assert again.exit_code == 0 and "2 kept from before" in again.stderr
    assert [r["status"] for r in _summary(out)] == ["succeeded"] * 3
    other = run(*args[:-2], "-o", str(out), "--resume", "--options", '{"intervals": "wald"}')
    assert "0 kept from before" in other.stderr  # other options: nothing is kept


def test_a_manifest_gives_each_file_its_values_relative_to_itself(
    folder: Path, tmp_path: Path
) -> None:
    manifest = folder / "manifest.csv"
    manifest.write_text(f"file,mass,stiffness,specimen\na.csv,{MASS},{STIFFNESS},AS-1\n"
                        "b.csv,12000,1.3e6,AS-2\n")  # fmt: skip
    out = tmp_path / "s.csv"
    done = run("batch", "--manifest", str(manifest), "--options", QUICK, "-o", str(out))
    assert done.exit_code == 0, done.stderr
    assert [r["file"] for r in _summary(out)] == ["a.csv", "b.csv"]


def test_a_file_without_a_mass_is_one_error_line(folder: Path) -> None:
    assert_error(run("batch", str(folder / "a.csv"), "--stiffness", "1e6"), 1, "no mass for")
    assert_error(run("batch", str(folder / "none.csv"), "--mass", "1", "--stiffness", "1"), 1,
                 "no file")  # fmt: skip


def test_a_batch_sent_to_the_service_is_followed_and_its_fits_listed(
    server: Server, folder: Path, tmp_path: Path
) -> None:
    out = tmp_path / "remote.csv"
    key = ["--url", server.url, "--api-key", server.key]
    done = run("batch", str(folder / "a.csv"), str(folder / "c.csv"), "--mass", str(MASS),
               "--stiffness", str(STIFFNESS), "--options", QUICK, "-o", str(out), *key)  # fmt: skip
    assert done.exit_code == 0, done.stderr
    rows = _summary(out)
    assert [r["status"] for r in rows] == ["succeeded", "failed"]
    assert rows[0]["fit_id"] and rows[0]["file"].endswith("a.csv")
    listed = run("fits", "list", *key, "--status", "succeeded")
    assert listed.exit_code == 0 and rows[0]["fit_id"] in listed.stdout
    shown = run("fits", "show", rows[0]["fit_id"], *key)
    assert shown.exit_code == 0 and "succeeded" in shown.stdout and "alpha" in shown.stdout
    assert_error(run("fits", "show", "nope", *key), 1, "the service answered 404")
    again = tmp_path / "again.csv"  # the same run sent again follows the batch made before
    sent = run("batch", str(folder / "a.csv"), str(folder / "c.csv"), "--mass", str(MASS),
               "--stiffness", str(STIFFNESS), "--options", QUICK, "-o", str(again),
               *key)  # fmt: skip
    assert sent.exit_code == 0, sent.stderr
    assert [r["fit_id"] for r in _summary(again)] == [r["fit_id"] for r in rows]
