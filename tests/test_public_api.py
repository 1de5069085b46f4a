"""Each package states its public API in ``__all__``."""

from __future__ import annotations

import importlib

import pytest


@pytest.mark.parametrize("name", ["model", "fitting", "service"])
def test_all_lists_exactly_the_public_names(name: str) -> None:
    module = importlib.import_module(name)
    exported = set(module.__all__)
    for item in exported:
        assert hasattr(module, item), f"{name}.{item} is in __all__ but missing"
    public = {
        n
        for n, v in vars(module).items()
        if not n.startswith("_") and not isinstance(v, type(importlib)) and n != "annotations"
    }
    assert public <= exported | {"__version__"}, sorted(public - exported)


def _loaded_after(statement: str) -> set[str]:
    import subprocess
    import sys

    code = (
        f"import sys; {statement}; "
        "print(','.join(m for m in ('fastapi', 'typer', 'matplotlib', 'starlette', 'uvicorn') "
        "if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return {m for m in out.stdout.strip().split(",") if m}


def test_model_loads_no_web_and_no_plotting() -> None:
    assert _loaded_after("import model") == set()


def test_fitting_loads_no_web() -> None:
    # lmfit itself imports matplotlib; the fitting code does not (checked below)
    assert _loaded_after("import fitting") <= {"matplotlib"}


@pytest.mark.parametrize("package", ["model", "fitting"])
def test_lower_layers_import_nothing_from_the_layers_above(package: str) -> None:
    import ast
    from pathlib import Path

    forbidden = {"fastapi", "typer", "matplotlib", "starlette", "uvicorn", "service"}
    if package == "model":
        forbidden.add("fitting")
    root = Path(__file__).resolve().parents[1] / package
    for path in root.rglob("*.py"):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            names: list[str] = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                names = [node.module]
            for name in names:
                assert name.split(".")[0] not in forbidden, f"{path.name} imports {name}"


@pytest.mark.parametrize("name", ["model", "fitting"])
def test_no_module_hides_an_exported_name(name: str) -> None:
    # the packages load their names lazily: a module named like an export would shadow it
    import pkgutil

    package = importlib.import_module(name)
    modules = {m.name for m in pkgutil.iter_modules(package.__path__)}
    assert not modules & set(package.__all__)
    for item in package.__all__:
        assert not isinstance(getattr(package, item), type(importlib)), item


def test_the_fit_options_load_without_the_numerics() -> None:
    import subprocess
    import sys

    code = (
        "import sys, fitting.options; print(sorted({'numba', 'scipy', 'lmfit'} & set(sys.modules)))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
