"""Internal: a package's public names, loaded from its modules when first used.

``import model.errors`` (or ``fitting.options``) then costs that module alone,
not every module of the package: the command line reads the fit options'
definitions at start-up without loading the numerics (PEP 562).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Sequence
from typing import Any


def lazy_exports(
    package: dict[str, Any], modules: Sequence[str]
) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """The ``__getattr__`` and ``__dir__`` of a package whose ``__all__`` names live in ``modules``.

    Parameters
    ----------
    package : dict
        The package's ``globals()``, holding its ``__name__`` and ``__all__``.
    modules : sequence of str
        The modules that define the names, imported all together on the first
        access to any of them (the cost of the package's eager imports, paid once).

    Notes
    -----
    No module of the package may be named like a name it exports: importing
    that module binds the module to the package's attribute of that name,
    which then hides the export (``tests/test_public_api.py`` checks).
    """

    def load_all() -> None:
        for name in modules:
            module = importlib.import_module(name)
            for item in package["__all__"]:
                if item not in package and hasattr(module, item):
                    package[item] = getattr(module, item)

    def getattr_(name: str) -> Any:
        if name in package["__all__"]:
            load_all()
            if name in package:
                return package[name]
        raise AttributeError(f"module {package['__name__']!r} has no attribute {name!r}")

    def dir_() -> list[str]:
        return sorted({*package, *package["__all__"]})

    return getattr_, dir_
