"""The test extra must bring every oracle: these imports fail loudly instead of skipping."""

import importlib

import pytest


@pytest.mark.parametrize(
    "module",
    ["control", "scipy", "sympy", "mpmath", "mujoco", "hypothesis", "matplotlib", "nbclient"],
)
def test_oracle_is_installed(module):
    importlib.import_module(module)


def test_extension_is_the_installed_build():
    import dobkit

    # The package must come from site-packages, never from a stale build in the source tree.
    assert "site-packages" in dobkit.__file__, dobkit.__file__
