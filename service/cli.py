"""The airspring command line: identification, predictions, sweeps, the HTTP service, example data.

Exit codes: 0 success; 1 a data or fit error (a measurement that cannot be read,
an identification refused, a parameter the model refuses, an error answer of
the service given with --url, or no answer at all), reported as one
"error: ..." line on standard error; 2 a usage error (an option out of range).
"""

from __future__ import annotations

import json
import sys
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from enum import StrEnum
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, Literal, NoReturn

import typer

from service.cli_db import db_app, upgraded_store_url
from service.cli_options import with_fit_options

if TYPE_CHECKING:  # the numerics and the web are imported by the commands that use them
    import httpx
    from pydantic import ValidationError

    from fitting import LoadCase, Measurement
    from service.formats import Presentable

__all__ = ["app", "main", "reported"]

app = typer.Typer(no_args_is_help=True, add_completion=False, help=__doc__, rich_markup_mode=None)
app.add_typer(db_app, name="db")


class OutputFormat(StrEnum):
    """What is printed on standard output."""

    json = "json"
    csv = "csv"


class Spacing(StrEnum):
    """Spacing of the frequency grid."""

    log = "log"
    linear = "linear"


class Quantity(StrEnum):
    """What ``predict`` evaluates."""

    transmissibility = "transmissibility"
    dynamic_stiffness = "dynamic_stiffness"


class SweptName(StrEnum):
    """The parameters a sweep can vary."""

    alpha = "alpha"
    beta1 = "beta1"
    beta2 = "beta2"
    xi1 = "xi1"
    xi2 = "xi2"


class SweepView(StrEnum):
    """What a sweep's plot and CSV show."""

    stiffness = "stiffness"
    transmissibility = "transmissibility"


class _ServiceAnswerError(Exception):
    """The service answered with an error (status >= 400)."""


def _fail(message: str, code: int) -> NoReturn:
    typer.echo(f"error: {message}", err=True)
    raise typer.Exit(code=code)


def _validation_line(exc: ValidationError) -> str:
    err = exc.errors()[0]
    where = ".".join(str(p) for p in err["loc"])
    message = str(err["msg"]).removeprefix("Value error, ")
    return f"{where}: {message}" if where else message


@contextmanager
def reported() -> Iterator[None]:
    """Turn the errors a user can act on into one line and an exit code."""
    import httpx
    from pydantic import ValidationError

    from model import AirspringError
    from service.store.errors import StoreError

    try:
        yield
    except (AirspringError, StoreError) as exc:
        _fail(str(exc), 1)
    except ValidationError as exc:
        _fail(_validation_line(exc), 2)
    except _ServiceAnswerError as exc:
        _fail(str(exc), 1)
    except httpx.HTTPError as exc:
        _fail(f"no answer from the service: {exc}", 1)


def _version(value: bool) -> None:
    if value:
        from importlib.metadata import PackageNotFoundError, version

        try:  # the installed metadata, as model.__version__ reads it, without the numerics
            number = version("airspring-id")
        except PackageNotFoundError:
            from model import __version__ as number
        typer.echo(f"airspring {number}")
        raise typer.Exit(code=0)


def _plot_path(value: Path | None) -> Path | None:
    if value is not None and value.suffix.lower() not in (".png", ".svg"):
        raise typer.BadParameter("the plot file must end in .png or .svg")
    return value


@app.callback()
def root(
    version: Annotated[
        bool,
        typer.Option("--version", callback=_version, is_eager=True, help="Print the version."),
    ] = False,
) -> None:
    """System identification of railway air-spring suspensions."""


# Options shared by several commands.
Alpha = Annotated[float | None, typer.Option(help="V/V_aux [-] (default: nominal 0.6).")]
Beta1 = Annotated[float | None, typer.Option(help="k1/k [-] (default: nominal 0.1).")]
Beta2 = Annotated[float | None, typer.Option(help="k2/k [-] (default: nominal 4).")]
Xi1 = Annotated[float | None, typer.Option(help="Orifice damping ratio [-] (default 0.2).")]
Xi2 = Annotated[float | None, typer.Option(help="Rubber damping ratio [-] (default 0.3).")]
Mass = Annotated[float | None, typer.Option(help="Body mass m [kg] (default 9600).")]
Stiffness = Annotated[float | None, typer.Option(help="Air-spring stiffness k [N/m] (1.2e6).")]
Format = Annotated[
    OutputFormat | None,
    typer.Option("--format", help="Print JSON or CSV (default json; none with --plot alone)."),
]
Plot = Annotated[
    Path | None,
    typer.Option(help="Also write a plot, PNG or SVG by the file's suffix.", callback=_plot_path),
]
Url = Annotated[
    str | None,
    typer.Option(help="Ask a running service at this base URL instead of computing here."),
]
SampleRate = Annotated[
    float | None,
    typer.Option(
        help="Time records without a time column: samples per second [Hz].",
        show_default=False,
    ),
]
Segment = Annotated[
    float | None,
    typer.Option(
        help="Time records: Welch segment [s] (default: 8 to 15 per record).",
        show_default=False,
    ),
]
Overlap = Annotated[
    float,
    typer.Option(help="Time records: overlap of the segments [-], 0 to 0.9."),
]
Estimator = Annotated[Literal["H1", "H2"], typer.Option(help="Time records: the estimator.")]
Record = Annotated[
    int | None,
    typer.Option(min=0, help="UFF files: the ratio record to fit, by index from 0.",
                 show_default=False),
]  # fmt: skip
Response = Annotated[
    str | None,
    typer.Option(help="UFF files: NODE or NODE:DIR of the response (the body), e.g. 2:+Z.",
                 show_default=False),
]  # fmt: skip
Reference = Annotated[
    str | None,
    typer.Option(help="UFF files: NODE or NODE:DIR of the reference (the bogie), e.g. 1:+Z.",
                 show_default=False),
]  # fmt: skip


def _uff_path(value: Path | None) -> Path | None:
    if value is not None and value.suffix.lower() != ".uff":
        raise typer.BadParameter("the UFF file must end in .uff")
    return value


UffOutput = Annotated[
    Path | None,
    typer.Option("-o", "--output", help="Also write the curve as UFF 58 (type 5), FILE.uff.",
                 callback=_uff_path, show_default=False),
]  # fmt: skip
ApiKey = Annotated[
    str | None,
    typer.Option(envvar="AIRSPRING_API_KEY", help="API key for --url.", show_default=False),
]


def _suspension(**values: float | None) -> dict[str, Any]:
    """The request-body form of the suspension options that were given."""
    parameters = {
        k: v for k, v in values.items() if v is not None and k not in ("mass", "stiffness")
    }
    body: dict[str, Any] = {"parameters": parameters}
    for name in ("mass", "stiffness"):
        if values.get(name) is not None:
            body[name] = values[name]
    return body


def _at_load(body: dict[str, Any], path: Path | None, pressure: float | None) -> dict[str, Any]:
    """The constants' fields of a predict body: none without ``--constants``."""
    from model import ParameterError
    from service.constants_file import read_constants_file

    if path is None:
        if pressure is not None:
            raise ParameterError("--pressure", "is given with --constants only")
        return {}
    if body["parameters"] or "stiffness" in body:
        raise ParameterError(
            "--constants", "give the parameters (and --stiffness) or --constants, not both"
        )
    del body["parameters"]
    if pressure is None or "mass" not in body:
        raise ParameterError("--constants", "needs --mass and --pressure (the load)")
    return read_constants_file(path) | {"gauge_pressure_pa": pressure}


class _Local:
    """Results computed here."""

    def __init__(self, result: Presentable) -> None:
        self.result = result

    def json(self) -> Any:
        encoded = getattr(self.result, "to_json_bytes", None)  # a prediction: the route's own
        if encoded is not None:
            return json.loads(encoded())
        return self.result.to_json().model_dump(mode="json")

    def csv(self) -> str:
        return self.result.to_csv()

    def image(self, kind: str) -> bytes:
        from service.plots import render

        return render(self.result.figure(), kind)

    def uff(self) -> bytes:
        from model import ParameterError
        from service.errors import NotAcceptableError
        from service.formats import Representation, encode

        try:
            return encode(Representation.UFF, self.result)[0]
        except NotAcceptableError:
            raise ParameterError(
                "--output", "UFF 58 is written of a transmissibility; this curve is not one"
            ) from None


def _headers(accept: str, key: str | None) -> dict[str, str]:
    headers = {"Accept": accept}
    if key:
        headers["Authorization"] = f"Bearer {key}"
    return headers


def _content(response: httpx.Response) -> bytes:
    """The body of a successful answer; an error answer becomes one line."""
    if response.status_code >= 400:
        try:
            problem = response.json()
            reason = f"{problem.get('title', '')}: {problem.get('detail', '')}"
        except ValueError:
            reason = response.text.strip()[:200]
        raise _ServiceAnswerError(f"the service answered {response.status_code} ({reason})")
    return response.content


class _Remote:
    """Results asked of a running service."""

    def __init__(self, url: str, path: str, body: Mapping[str, Any], key: str | None) -> None:
        self.endpoint = url.rstrip("/") + path
        self.body = dict(body)
        self.key = key

    def _post(self, accept: str) -> bytes:
        import httpx

        response = httpx.post(
            self.endpoint, json=self.body, headers=_headers(accept, self.key), timeout=60.0
        )
        return _content(response)

    def json(self) -> Any:
        return json.loads(self._post("application/json"))

    def csv(self) -> str:
        return self._post("text/csv").decode()

    def image(self, kind: str) -> bytes:
        return self._post("image/png" if kind == "png" else "image/svg+xml")

    def uff(self) -> bytes:
        return self._post("application/x-uff")


def _emit(
    source: _Local | _Remote, fmt: OutputFormat | None, plot: Path | None, output: Path | None
) -> None:
    """Print the result as JSON or CSV, write its plot and its UFF file."""
    if output is not None:
        output.write_bytes(source.uff())
        typer.echo(f"wrote {output}", err=True)
    shown = fmt or (None if plot or output else OutputFormat.json)
    if shown is OutputFormat.json:
        typer.echo(json.dumps(source.json(), indent=2))
    elif shown is OutputFormat.csv:
        typer.echo(source.csv(), nl=False)
    if plot is not None:
        plot.write_bytes(source.image("png" if plot.suffix.lower() == ".png" else "svg"))
        typer.echo(f"wrote {plot}", err=True)


def _pairs(values: Sequence[str] | None, what: str) -> list[tuple[str, str]]:
    from fitting.options import split_assignment

    try:
        return [split_assignment(v, what) for v in values or ()]
    except ValueError as exc:
        raise typer.BadParameter(str(exc)) from None


def _columns(values: list[str] | None) -> list[str] | None:
    _pairs(values, "ROLE=HEADER")
    return values


@contextmanager
def _progress(message: str) -> Iterator[None]:
    """A spinner on standard error while something long runs, only on a terminal."""
    if not sys.stderr.isatty():
        yield
        return
    from rich.console import Console

    with Console(stderr=True).status(message):
        yield


def _source(file: str) -> bytes | Path:
    """The CSV: standard input for ``-``, else the path."""
    return typer.get_binary_stream("stdin").read() if file == "-" else Path(file)


def _upload_bytes(source: bytes | Path) -> bytes:
    from model import MeasurementError

    if isinstance(source, bytes):
        return source
    try:
        return source.read_bytes()
    except OSError as exc:
        raise MeasurementError(f"cannot read {source}: {exc.strerror or exc}") from exc


@dataclass(frozen=True)
class _FitRequest:
    """What ``airspring fit`` asks for, besides the file, the mass and the stiffness."""

    options: dict[str, Any]  # the FitOptions fields that were given
    option_text: dict[str, list[str]]  # fixed and bounds as typed
    columns: dict[str, str] | None
    averages: float | None
    spectral: dict[str, Any]  # SpectralOptions fields, for time records
    uff: dict[str, Any]  # UffSelection fields, for UFF files
    quantity: str | None = None  # what a CSV file holds, when its columns do not say

    def form(self, mass: float, stiffness: float) -> dict[str, Any]:
        """The multipart fields of ``POST /v1/identify/upload``."""
        inside = {k: v for k, v in self.options.items() if k not in self.option_text}
        form: dict[str, Any] = {
            "mass": repr(mass),
            "stiffness": repr(stiffness),
            **self.option_text,
            "columns": [f"{k}={v}" for k, v in (self.columns or {}).items()],
            "options": json.dumps(inside),
        }
        if self.averages is not None:
            form["averages"] = repr(self.averages)
        given = {**self.spectral, **self.uff, "quantity": self.quantity}
        form |= {k: str(v) for k, v in given.items() if v is not None}
        return form


def _fit_here(
    source: bytes | Path, mass: float, stiffness: float, request: _FitRequest,
    files: tuple[Path | None, Path | None],
) -> tuple[dict[str, Any], bytes | None, bytes | None]:  # fmt: skip
    """Read and identify in this process: the result's JSON form, the plot's bytes and
    the model's UFF file (``files``: the plot and the UFF output asked for)."""
    from fitting import FitOptions
    from fitting.spectral import SpectralOptions
    from fitting.uff_reader import UffSelection
    from service import fits
    from service.plots import render

    options = FitOptions(**request.options)
    job = fits.FitJob(
        source, mass, stiffness, options, request.columns, request.averages,
        spectral=SpectralOptions(**request.spectral), uff=UffSelection(**request.uff),
        quantity=request.quantity,
    )  # fmt: skip
    done = fits.run(job)
    plot, output = files
    image = None if plot is None else render(done.figure(), plot.suffix[1:].lower())
    return dict(done.report), image, None if output is None else done.to_uff()


def _fit_there(
    url: str,
    key: str | None,
    upload: tuple[str, bytes],
    form: dict[str, Any],
    wanted: tuple[Path | None, Path | None],
) -> tuple[dict[str, Any], bytes | None, bytes | None]:
    """Send the file to a running service; for a plot or a UFF file, ask again (same seed,
    same fit)."""
    import httpx

    endpoint = url.rstrip("/") + "/v1/identify/upload"
    files = {"file": (*upload, "application/octet-stream")}

    def ask(accept: str, query: dict[str, str]) -> bytes:
        return _content(
            httpx.post(
                endpoint,
                data=form,
                files=files,
                params=query,
                headers=_headers(accept, key),
                timeout=300.0,
            )
        )

    plot, output = wanted
    result = json.loads(ask("application/json", {}))
    image = None if plot is None else ask("*/*", {"plot": plot.suffix[1:].lower()})
    return result, image, None if output is None else ask("application/x-uff", {})


@app.command()
@with_fit_options
def fit(
    file: Annotated[
        str, typer.Argument(metavar="FILE", help="The measurement as CSV ('-' for standard input).")
    ],
    mass: Annotated[float, typer.Option(help="Body mass m [kg]; required.", show_default=False)],
    stiffness: Annotated[
        float, typer.Option(help="Air-spring stiffness k [N/m]; required.", show_default=False)
    ],
    options: dict[str, Any],
    option_text: dict[str, list[str]],
    columns: Annotated[
        list[str] | None,
        typer.Option(
            metavar="ROLE=HEADER",
            help="Which CSV column holds what, by header or 0-based index (repeatable).",
            callback=_columns,
        ),
    ] = None,
    averages: Annotated[
        float | None, typer.Option(min=1, help="Averages behind a coherence column.")
    ] = None,
    sample_rate: SampleRate = None,
    segment: Segment = None,
    overlap: Overlap = 0.5,
    estimator: Estimator = "H1",
    record: Record = None,
    response: Response = None,
    reference: Reference = None,
    quantity: Annotated[
        Quantity | None,
        typer.Option(
            help="What a CSV file holds when its columns do not say: dynamic_stiffness reads "
            "Re and Im columns as K [N/m].",
            show_default=False,
        ),
    ] = None,
    as_json: Annotated[
        bool, typer.Option("--json", help="Print the result as JSON instead of a table.")
    ] = False,
    plot: Plot = None,
    output: UffOutput = None,
    url: Url = None,
    api_key: ApiKey = None,
) -> None:
    """Identify alpha, beta1, beta2, xi1, xi2 from a measured transmissibility in a CSV file.

    FILE may instead hold time records of the bogie and the body (header time, bogie,
    body): the transmissibility is estimated from them first (see airspring frf). Or
    FILE is a UFF dataset 58 file (58b too): a transmissibility or FRF record, or a
    pair of time responses (--record, --response, --reference pick them).
    """
    from service import fits

    request = _FitRequest(
        options=options,
        option_text=option_text,
        columns=dict(_pairs(columns, "ROLE=HEADER")) or None,
        averages=averages,
        spectral=_spectral(sample_rate, segment, overlap, estimator),
        uff={"record": record, "response": response, "reference": reference},
        quantity=None if quantity is None else quantity.value,
    )
    where = f" at {url}" if url else ""
    with reported(), _progress(f"identifying from {file}{where} ..."):
        source = _source(file)
        if url is None:
            result, image, uff = _fit_here(source, mass, stiffness, request, (plot, output))
        else:
            name = "stdin.csv" if file == "-" else Path(file).name
            upload, form = (name, _upload_bytes(source)), request.form(mass, stiffness)
            result, image, uff = _fit_there(url, api_key, upload, form, (plot, output))
    typer.echo(json.dumps(result, indent=2) if as_json else fits.report_text(result).rstrip())
    for path, content in ((plot, image), (output, uff)):
        if path is not None and content is not None:
            path.write_bytes(content)
            typer.echo(f"wrote {path}", err=True)


def _spectral(
    sample_rate: float | None, segment: float | None, overlap: float, estimator: str
) -> dict[str, Any]:
    """The SpectralOptions fields of the command line, by the names of the form (the
    defaults, as SpectralOptions has them, count as not given)."""
    return {"sample_rate_hz": sample_rate, "segment_s": segment, "overlap": overlap,
            "estimator": estimator}  # fmt: skip


@app.command()
def frf(
    file: Annotated[
        str,
        typer.Argument(
            metavar="FILE",
            help="Time records as CSV (time, bogie, body) or a UFF file of two time responses.",
        ),
    ],
    output: Annotated[
        Path | None,
        typer.Option(
            "-o",
            "--output",
            help="Write the estimate here: UFF 58 for FILE.uff, else CSV (else print it).",
        ),
    ] = None,
    sample_rate: SampleRate = None,
    segment: Segment = None,
    overlap: Overlap = 0.5,
    estimator: Estimator = "H1",
    response: Response = None,
    reference: Reference = None,
) -> None:
    """Estimate the transmissibility body/bogie (with coherence) from time records."""
    from fitting import read_measurement
    from fitting.spectral import SpectralOptions
    from fitting.time_record_reader import is_time_records
    from fitting.uff_reader import UffSelection
    from fitting.uff_records import is_uff, uff_records
    from model import MeasurementError

    with reported():
        raw = _upload_bytes(_source(file))
        if not (is_time_records(raw) or is_uff(raw)):
            raise MeasurementError("FILE holds no time records: its header names no bogie and "
                                   "body columns (time, bogie, body), nor is it UFF")  # fmt: skip
        if is_uff(raw) and not any(r.func_type == 1 for r in uff_records(raw)):
            raise MeasurementError("FILE holds no time responses (UFF function type 1)")
        spectral = SpectralOptions(**_spectral(sample_rate, segment, overlap, estimator))
        uff = UffSelection(response=response, reference=reference)
        m = read_measurement(raw, spectral=spectral, uff=uff if is_uff(raw) else None)
    assert m.phase_rad is not None and m.coherence is not None and m.averages is not None
    if output is not None and output.suffix.lower() == ".uff":
        from fitting.uff_writer import write_uff

        text = write_uff(m.frequency_hz, m.complex_values, description="H_z estimated "
                         "from time records", coherence=m.coherence)  # fmt: skip
        output.write_bytes(text)
        typer.echo(f"wrote {output} ({m.n_points} frequencies)", err=True)
        return
    _write_frf_csv(m, output)


def _write_frf_csv(m: Measurement, output: Path | None) -> None:
    """The estimate as CSV, printed or written to ``output``."""
    import numpy as np

    from service.formats import csv_text

    assert m.phase_rad is not None and m.coherence is not None and m.averages is not None
    columns = {
        "frequency_hz": m.frequency_hz,
        "magnitude": m.magnitude,
        "phase_deg": np.degrees(m.phase_rad),
        "coherence": m.coherence,
        "averages": m.averages,  # the effective number: read back, the same weights
    }
    text = csv_text(list(m.notes), columns)
    if output is None:
        typer.echo(text, nl=False)
    else:
        output.write_text(text)
        typer.echo(f"wrote {output} ({m.n_points} frequencies)", err=True)


@app.command()
def predict(
    alpha: Alpha = None,
    beta1: Beta1 = None,
    beta2: Beta2 = None,
    xi1: Xi1 = None,
    xi2: Xi2 = None,
    mass: Mass = None,
    stiffness: Stiffness = None,
    start: Annotated[float, typer.Option(help="First frequency [Hz].")] = 0.1,
    stop: Annotated[float, typer.Option(help="Last frequency [Hz].")] = 10.0,
    points: Annotated[int, typer.Option(min=2, help="Number of frequencies.")] = 200,
    spacing: Annotated[Spacing, typer.Option(help="Grid spacing.")] = Spacing.log,
    quantity: Annotated[Quantity, typer.Option(help="What to evaluate.")] = (
        Quantity.transmissibility
    ),
    constants: Annotated[
        Path | None,
        typer.Option(
            help="The air spring's constants instead of the parameters: a load-case result "
            "(fit-cases --json; then with the 95 % band) or a JSON object of the six.",
        ),
    ] = None,
    pressure: Annotated[
        float | None, typer.Option(help="Gauge pressure p_g at this load [Pa]; with --constants.")
    ] = None,
    fmt: Format = None,
    plot: Plot = None,
    output: UffOutput = None,
    url: Url = None,
    api_key: ApiKey = None,
) -> None:
    """Transmissibility (or dynamic stiffness) and derived figures of one suspension.

    Give the parameters (and --stiffness), or --constants FILE with --mass and --pressure.
    """
    from service import results
    from service.schemas import PredictRequest

    body = _suspension(
        alpha=alpha, beta1=beta1, beta2=beta2, xi1=xi1, xi2=xi2, mass=mass, stiffness=stiffness
    )
    with reported():
        body |= _at_load(body, constants, pressure)
    body["grid"] = {"start_hz": start, "stop_hz": stop, "points": points, "spacing": spacing.value}
    body["quantity"] = quantity.value
    with reported():
        if url is None:
            _emit(_Local(results.predict(PredictRequest.model_validate(body))), fmt, plot, output)
        else:
            _emit(_Remote(url, "/v1/predict", body, api_key), fmt, plot, output)


@app.command()
def sweep(
    name: Annotated[SweptName, typer.Argument(help="The parameter to vary.")],
    start: Annotated[float, typer.Argument(help="Its first value [-].")],
    stop: Annotated[float, typer.Argument(help="Its last value [-].")],
    steps: Annotated[int, typer.Option(min=2, max=200, help="Number of values.")] = 5,
    kind: Annotated[
        SweepView,
        typer.Option(help="Show k_e/k against the value (Figs. 3-5) or |H_z| (Figs. 6-8)."),
    ] = SweepView.transmissibility,
    alpha: Alpha = None,
    beta1: Beta1 = None,
    beta2: Beta2 = None,
    xi1: Xi1 = None,
    xi2: Xi2 = None,
    mass: Mass = None,
    stiffness: Stiffness = None,
    fmt: Format = None,
    plot: Plot = None,
    url: Url = None,
    api_key: ApiKey = None,
) -> None:
    """Sweep one parameter from START to STOP, the others fixed (the paper's Figs. 3-8)."""
    from service import results
    from service.schemas import SweepRequest

    body: dict[str, Any] = {
        "parameter": name.value,
        "start": start,
        "stop": stop,
        "steps": steps,
        "plot": kind.value,
        "base": _suspension(
            alpha=alpha, beta1=beta1, beta2=beta2, xi1=xi1, xi2=xi2, mass=mass, stiffness=stiffness
        ),
    }
    with reported():
        if url is None:
            _emit(_Local(results.sweep(SweepRequest.model_validate(body))), fmt, plot, None)
        else:
            _emit(_Remote(url, "/v1/sweep", body, api_key), fmt, plot, None)


@app.command()
def serve(
    host: Annotated[str, typer.Option(help="Address to listen on.")] = "127.0.0.1",
    port: Annotated[
        int,
        typer.Option(min=0, max=65535, envvar="AIRSPRING_PORT", help="Port to listen on."),
    ] = 8000,
    workers: Annotated[
        int | None,
        typer.Option(
            min=1,
            help="Processes for identifications (default: AIRSPRING_WORKERS "
            "or the number of CPUs). The HTTP server itself is one process.",
        ),
    ] = None,
    root_path: Annotated[
        str,
        typer.Option(
            envvar="AIRSPRING_ROOT_PATH",
            help="The path prefix a reverse proxy serves the service under and strips "
            "(/airspring): the web page and the API docs then call the API under it.",
        ),
    ] = "",
) -> None:
    """Run the HTTP service (service.app) with uvicorn; settings from AIRSPRING_* variables."""
    import uvicorn

    from service.app import create_app
    from service.config import Settings
    from service.connections import HEALTH_ROOM, guarded_protocol

    with reported():
        settings = Settings(workers=workers) if workers is not None else Settings()
        upgraded_store_url(settings.database_url)  # one error line, not a traceback
    protocol = guarded_protocol(
        header_timeout_s=settings.header_timeout_s,
        body_timeout_s=settings.body_timeout_s,
        max_connections=settings.max_connections,
    )
    uvicorn.run(
        create_app(settings),
        host=host,
        port=port,
        log_level=settings.log_level.lower(),
        access_log=False,
        http=protocol,
        # uvicorn's own cap, above ours by the room kept for the health probes
        limit_concurrency=settings.max_connections + HEALTH_ROOM,
        root_path=root_path.rstrip("/"),
    )


def _g(value: float) -> str:
    return f"{value:.7g}"


def _write_records(path: Path, given: dict[str, float | None], seed: int) -> None:
    """``airspring example --records``: synthetic time records of the suspension given."""
    from model import SuspensionParameters
    from service.time_record_example import write_records

    with reported():
        params = SuspensionParameters(**{k: v for k, v in given.items() if v is not None})
        written = write_records(path, params, seed=seed)
    typer.echo(f"wrote {written}", err=True)


@app.command()
def example(
    noise: Annotated[
        float, typer.Option(min=0, help="Standard deviation of the noise on ln|H| [-].")
    ] = 0.01,
    phase_noise_deg: Annotated[
        float, typer.Option(min=0, help="Standard deviation of the phase noise [deg].")
    ] = 0.5,
    seed: Annotated[int, typer.Option(min=0, help="Seed of numpy's default_rng.")] = 0,
    points: Annotated[int, typer.Option(min=2, help="Number of frequencies.")] = 200,
    start: Annotated[float, typer.Option(help="First frequency [Hz].")] = 0.1,
    stop: Annotated[float, typer.Option(help="Last frequency [Hz].")] = 10.0,
    alpha: Alpha = None,
    beta1: Beta1 = None,
    beta2: Beta2 = None,
    xi1: Xi1 = None,
    xi2: Xi2 = None,
    mass: Mass = None,
    stiffness: Stiffness = None,
    cases: Annotated[
        Path | None,
        typer.Option(
            metavar="DIR",
            help="Instead, write a synthetic three-case load campaign (tare, half, laden) "
            "into DIR: its CSVs, manifest.csv for fit-cases and truth.json.",
        ),
    ] = None,
    records: Annotated[
        Path | None,
        typer.Option(
            metavar="FILE",
            help="Instead, write 300 s of synthetic time records (time, bogie, body at "
            "50 Hz) of the suspension on a random track into FILE.",
        ),
    ] = None,
) -> None:
    """Write a synthetic measured transmissibility as CSV, with the true values as # lines."""
    if records is not None:
        given = {"alpha": alpha, "beta1": beta1, "beta2": beta2, "xi1": xi1, "xi2": xi2,
                 "mass": mass, "stiffness": stiffness}  # fmt: skip
        _write_records(records, given, seed)
        return
    if cases is not None:
        from service.load_case_example import write_campaign

        with reported():
            written = write_campaign(cases, noise=noise, seed=seed)
        typer.echo(f"wrote {written}", err=True)
        return
    import numpy as np

    from model import SuspensionParameters, transmissibility
    from service.formats import csv_text
    from service.schemas import FrequencyGrid

    given = dict(alpha=alpha, beta1=beta1, beta2=beta2, xi1=xi1, xi2=xi2)
    given.update(mass=mass, stiffness=stiffness)
    with reported():
        grid = FrequencyGrid(start_hz=start, stop_hz=stop, points=points, spacing="log")
        params = SuspensionParameters(**{k: v for k, v in given.items() if v is not None})
    f = grid.frequencies()
    h = transmissibility(params, f)
    rng = np.random.default_rng(seed)
    magnitude = np.abs(h) * np.exp(rng.normal(0.0, noise, f.size))
    phase = np.degrees(np.unwrap(np.angle(h))) + rng.normal(0.0, phase_noise_deg, f.size)
    true = ", ".join(f"{k} = {v:g}" for k, v in params.dimensionless().items())
    comments = [
        "Synthetic measurement of H_z = z/z0 (car body over bogie), written by airspring example",
        f"true parameters: {true}",
        f"mass = {params.mass:g} kg, stiffness = {params.stiffness:g} N/m",
        f"noise: ln|H| + normal(0, {noise:g}); phase + normal(0, {phase_noise_deg:g}) deg; "
        f"numpy default_rng({seed}), magnitude noise drawn first",
        f"{points} log-spaced frequencies from {start:g} to {stop:g} Hz; phase unwrapped, "
        "exp(j omega t) convention (a lag is negative)",
    ]
    columns = {
        "Frequency (Hz)": [_g(v) for v in f],
        "Magnitude [-]": [_g(v) for v in magnitude],
        "Phase (deg)": [_g(v) for v in phase],
    }
    typer.echo(csv_text(comments, columns), nl=False)


@app.command("fit-cases")
def fit_cases(
    manifest: Annotated[
        Path,
        typer.Argument(
            help="CSV with the columns file, mass, gauge_pressure_pa, label (paths relative "
            "to it), one row per load case."
        ),
    ],
    intervals: Annotated[
        Literal["profile", "wald"], typer.Option(help="95 % intervals.", show_default=True)
    ] = "profile",
    as_json: Annotated[
        bool, typer.Option("--json", help="Print the result as JSON instead of a table.")
    ] = False,
    fix: Annotated[
        list[str] | None,
        typer.Option(metavar="NAME=VALUE", help="Hold a constant at a value (repeat)."),
    ] = None,
    sharing: Annotated[
        list[str] | None,
        typer.Option(
            metavar="NAME=MODE",
            help="per_case: a constant of its own in each case; proportional_to_pressure: "
            "orifice_damping_n_s_per_m scaled by p / p_atm (repeat).",
        ),
    ] = None,
    prior: Annotated[
        list[str] | None,
        typer.Option(
            metavar="NAME=MEAN:SD",
            help="A Gaussian prior on a constant, in its unit (repeat), e.g. "
            "rubber_stiffness_n_per_m=4.8e6:0.5e6 from a data sheet.",
        ),
    ] = None,
    time_budget: Annotated[
        float | None,
        typer.Option(
            min=0.0, help="Wall-time budget [s]; past it the result says converged: false."
        ),
    ] = None,
    sample_rate: SampleRate = None,
    segment: Segment = None,
    overlap: Overlap = 0.5,
    estimator: Estimator = "H1",
    plot: Plot = None,
    url: Url = None,
    api_key: ApiKey = None,
) -> None:
    """Identify the six constants of an air spring from load cases at different pressures.

    A case's file may hold time records (read with --sample-rate, --segment, --overlap,
    --estimator) or be UFF 58, as for airspring fit.
    """
    from fitting.spectral import SpectralOptions
    from service import load_case_manifest as manifests

    setup = {
        "fixed": {k: _number(k, v) for k, v in _pairs(fix, "NAME=VALUE")},
        "sharing": dict(_pairs(sharing, "NAME=MODE")),
    }
    options = _case_options(intervals, prior, time_budget)
    with reported(), _progress(f"fitting the load cases of {manifest} ..."):
        spectral = SpectralOptions(**_spectral(sample_rate, segment, overlap, estimator))
        cases = manifests.read_manifest(manifest, spectral)
        if url is None:
            result, image = _cases_here(cases, setup | options, plot)
        else:
            body = manifests.request_body(cases) | setup | {"options": options}
            result, image = _cases_there(url, api_key, body, plot)
    typer.echo(json.dumps(result, indent=2) if as_json else manifests.report_text(result).rstrip())
    if plot is not None and image is not None:
        plot.write_bytes(image)
        typer.echo(f"wrote {plot}", err=True)


def _number(name: str, text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise typer.BadParameter(f"{name}: {text!r} is not a number") from None


def _case_options(
    intervals: str, prior: list[str] | None, time_budget: float | None
) -> dict[str, Any]:
    """The options of a load-case fit given on the command line (text parsed)."""
    from fitting.options import parse_option
    from model.errors import OptionError

    options: dict[str, Any] = {"intervals": intervals}
    if prior:
        try:
            options["priors"] = parse_option("priors", prior)
        except OptionError as exc:
            raise typer.BadParameter(str(exc), param_hint="--prior") from None
    if time_budget is not None:
        options["time_budget_s"] = time_budget
    return options


def _cases_here(
    cases: list[LoadCase], setup: dict[str, Any], plot: Path | None
) -> tuple[dict[str, Any], bytes | None]:
    """Fit the load cases in this process: the result's JSON form and the plot's bytes."""
    from fitting import identify_load_cases
    from service.load_case_fits import LoadCasesFit
    from service.plots import render

    fit = LoadCasesFit(cases, identify_load_cases(cases, **setup))
    image = None if plot is None else render(fit.figure(), plot.suffix[1:].lower())
    return fit.result.to_dict(), image


def _cases_there(
    url: str, key: str | None, body: dict[str, Any], plot: Path | None
) -> tuple[dict[str, Any], bytes | None]:
    """Ask a running service; for a plot, ask a second time (same seed, same fit)."""
    import httpx

    endpoint = url.rstrip("/") + "/v1/identify/load-cases"

    def ask(accept: str, query: dict[str, str]) -> bytes:
        answer = httpx.post(
            endpoint, json=body, params=query, headers=_headers(accept, key), timeout=300.0
        )
        return _content(answer)

    result = json.loads(ask("application/json", {}))
    image = None if plot is None else ask("*/*", {"plot": plot.suffix[1:].lower()})
    return result, image


from service.cli_batch import batch_command  # noqa: E402  (they use this module's helpers)
from service.cli_fits import fits_app  # noqa: E402

app.command("batch")(batch_command)
app.add_typer(fits_app, name="fits")


def main() -> None:
    """Entry point of the ``airspring`` console script."""
    app()
