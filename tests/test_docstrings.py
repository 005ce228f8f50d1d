"""Every public object has a numpydoc docstring with an Examples section, and its examples run.

The public objects are those of the API reference (docs/api.rst), which must list every name
of the public modules' ``__all__``, and the public methods of its classes. The examples run
here with :mod:`doctest`: ``pytest --doctest-modules`` reads ``.py`` files and does not find
the Rust extension's objects. The namespace holds ``dobkit`` and ``np`` only; the flags are
``NORMALIZE_WHITESPACE`` and ``ELLIPSIS``.
"""

from __future__ import annotations

import doctest
import importlib
import inspect
import re
from pathlib import Path

import numpy as np
import pytest

import dobkit

API = Path(__file__).resolve().parent.parent / "docs" / "api.rst"
MODULES = [
    "dobkit",
    "dobkit.robots",
    "dobkit.signals",
    "dobkit.codegen",
    "dobkit.mujoco",
    "dobkit.plotting",
]


def _api_names() -> list[str]:
    """The fully qualified names the API reference documents, in its order."""
    names: list[str] = []
    module = "dobkit"
    in_summary = False
    for line in API.read_text().splitlines():
        if m := re.match(r"\.\. (?:currentmodule|module):: (\S+)", line):
            module = m.group(1)
        elif line.startswith(".. autosummary::"):
            in_summary = True
        elif in_summary and line.startswith("   ") and not line.strip().startswith(":"):
            if line.strip():
                names.append(f"{module}.{line.strip()}")
        elif line.strip() and not line.startswith("   "):
            in_summary = False
    return names


def _resolve(qualified: str) -> object:
    """The object of a name of the reference, looked up by attribute from its module.

    By attribute, not by import: ``dobkit.margins`` is the function that the package's
    ``__init__`` exports, not the submodule of the same name.
    """
    path, *rest = qualified.split(".")
    obj: object = importlib.import_module(path)
    for name in rest:
        path = f"{path}.{name}"
        # a submodule that the package does not import (dobkit.mujoco, dobkit.plotting)
        obj = getattr(obj, name) if hasattr(obj, name) else importlib.import_module(path)
    return obj


NAMES = _api_names()


def _methods() -> list[str]:
    """The public methods the documented classes define themselves.

    Inherited ones are checked on the class that defines them; properties are attributes.
    """
    out = []
    for name in NAMES:
        cls = _resolve(name)
        if not inspect.isclass(cls) or issubclass(cls, BaseException):
            continue
        for attr, raw in vars(cls).items():
            if attr.startswith("_") or isinstance(raw, property):
                continue
            if type(raw).__name__ in ("getset_descriptor", "member_descriptor"):
                continue
            if callable(getattr(cls, attr)):
                out.append(f"{name}.{attr}")
    return out


METHODS = _methods()


def test_the_api_reference_lists_every_public_name():
    documented = {id(_resolve(n)) for n in NAMES}
    missing = []
    for module_name in MODULES:
        module = importlib.import_module(module_name)
        for name in module.__all__:
            obj = getattr(module, name)
            if inspect.ismodule(obj) or not callable(obj):
                continue  # submodules and constants (__version__) have no page of their own
            if id(obj) not in documented:
                missing.append(f"{module_name}.{name}")
    assert not missing, f"not in docs/api.rst: {missing}"


def test_there_are_methods_to_check():
    assert len(METHODS) > 60 and "dobkit.TransferFunction.minreal" in METHODS


@pytest.mark.parametrize("name", NAMES + METHODS)
def test_examples_run(name):
    obj = _resolve(name)
    doc = inspect.getdoc(obj) or ""
    assert re.search(r"^Examples\n--------\n", doc, re.M), f"{name}: no Examples section"
    test = doctest.DocTestParser().get_doctest(doc, {"dobkit": dobkit, "np": np}, name, None, 0)
    assert test.examples, f"{name}: the Examples section has no >>> example"
    runner = doctest.DocTestRunner(optionflags=doctest.NORMALIZE_WHITESPACE | doctest.ELLIPSIS)
    runner.run(test)
    result = runner.summarize(verbose=False)
    assert result.failed == 0, f"{name}: {result.failed} example(s) failed (output above)"
