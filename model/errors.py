"""The exception hierarchy of airspring-id, in one place.

Every error the project raises on purpose derives from :class:`AirspringError`
and from the builtin that describes its kind, so callers may catch either::

    AirspringError
    ├── ParameterError (ValueError)        a model parameter is invalid
    ├── MeasurementError (ValueError)      a measurement cannot be read or used
    ├── RequestFieldError (ValueError)     a field of a request (body, form, options) is invalid
    │   └── OptionError (RequestFieldError, IdentificationError)
    │                                      an option of an identification is invalid
    └── IdentificationError (RuntimeError) an identification cannot be carried out
        └── NotIdentifiableError (IdentificationError, ValueError)
                                           the request asks for what the data cannot tell

The service maps each base class to one problem+json response, and the CLI
prints the message of any of them as one line.
"""

from __future__ import annotations

from collections.abc import Sequence

__all__ = [
    "AirspringError",
    "IdentificationError",
    "MeasurementError",
    "NotIdentifiableError",
    "OptionError",
    "ParameterError",
    "RequestFieldError",
]


class AirspringError(Exception):
    """Base class of every error raised on purpose by airspring-id."""


class ParameterError(AirspringError, ValueError):
    """A model parameter is missing, non-finite or outside its physical range.

    Parameters
    ----------
    field : str
        Name of the offending parameter (``"alpha"``, ``"mass"``, ...).
    message : str
        What is wrong, in words a user can act on.
    """

    def __init__(self, field: str, message: str) -> None:
        self.field = field
        self.reason = message
        super().__init__(f"{field}: {message}")

    def __reduce__(self) -> tuple[type[ParameterError], tuple[str, str]]:
        return (type(self), (self.field, self.reason))


class MeasurementError(AirspringError, ValueError):
    """A measurement cannot be read or used.

    Parameters
    ----------
    message : str
        What is wrong.
    row : int or None
        1-based line number in the source file, when the problem has one.
    column : str or None
        Column name (as written in the header) or field name.
    index : int or None
        0-based position of the offending value in an array input (a list of
        the JSON API, an array given to
        :meth:`~fitting.measurement.Measurement.from_arrays`), when the
        problem has one and the input has no file lines. Not added to the
        message, which says ``at index N`` itself where it applies.
    file : str or None
        The name of the file, where several are read together (the load cases
        of an upload); the message starts with it.
    """

    def __init__(
        self,
        message: str,
        *,
        row: int | None = None,
        column: str | None = None,
        index: int | None = None,
        file: str | None = None,
    ) -> None:
        self.row = row
        self.column = column
        self.index = index
        self.file = file
        self.reason = message
        where = [] if file is None else [file]
        if row is not None:
            where.append(f"row {row}")
        if column is not None:
            where.append(f"column {column!r}")
        prefix = (", ".join(where) + ": ") if where else ""
        super().__init__(prefix + message)

    def __reduce__(self) -> tuple[object, ...]:
        return (
            _rebuild_measurement_error,
            (self.reason, self.row, self.column, self.index, self.file),
        )


class RequestFieldError(AirspringError, ValueError):
    """A field of a request is invalid: a limit, a combination, a value read by hand.

    Raised by code that the HTTP service and the command line share, for what
    a request's schema cannot check by itself (a limit of the settings, a form
    field parsed by hand). The service answers it as the 422 of a request that
    does not follow its schema; the command line prints its message.

    Parameters
    ----------
    errors : sequence of (path, message)
        Each invalid field: its path in the request (``("grid", "points")``,
        ``("options", "max_starts")``) and what is wrong. At least one.
    body : object, optional
        What was validated, for locating the fields (the parsed body or form).
    """

    def __init__(
        self,
        errors: Sequence[tuple[tuple[str | int, ...], str]],
        body: object = None,
    ) -> None:
        if not errors:
            raise ValueError("a RequestFieldError needs at least one error")
        self.errors = [(tuple(path), message) for path, message in errors]
        self.body = body
        path, message = self.errors[0]
        where = ".".join(str(p) for p in path)
        more = f" (and {len(self.errors) - 1} more)" if len(self.errors) > 1 else ""
        super().__init__(f"{where}: {message}{more}" if where else f"{message}{more}")

    def __reduce__(self) -> tuple[object, ...]:
        return (type(self), (self.errors, self.body))


class IdentificationError(AirspringError, RuntimeError):
    """An identification cannot be carried out as requested."""


class NotIdentifiableError(IdentificationError, ValueError):
    """The request asks for a parameter combination the data cannot determine."""


class OptionError(RequestFieldError, IdentificationError):
    """An option of an identification is invalid (:class:`fitting.FitOptions`).

    Parameters
    ----------
    field : str
        The option, dotted into its entry where it has one (``"max_starts"``,
        ``"bounds.alpha"``, ``"priors.xi2"``).
    reason : str
        What is wrong, in words a user can act on.
    """

    def __init__(self, field: str, reason: str) -> None:
        self.field = field
        self.reason = reason
        super().__init__([(tuple(field.split(".")), reason)])

    def __reduce__(self) -> tuple[object, ...]:
        return (type(self), (self.field, self.reason))


def _rebuild_measurement_error(
    message: str,
    row: int | None,
    column: str | None,
    index: int | None = None,
    file: str | None = None,
) -> MeasurementError:
    """Unpickle a :class:`MeasurementError` (its constructor takes keywords).

    ``index`` and ``file`` default to None so that a pickle made before them still loads.
    """
    return MeasurementError(message, row=row, column=column, index=index, file=file)
