"""Sphinx configuration of dobkit's documentation site.

Built by the test command with warnings as errors (``python -m sphinx -W -E docs
docs/_build/html``): a docstring numpydoc cannot parse, a broken cross-reference or a notebook
that raises fails CI. The tutorials are the notebooks of ``notebooks/``, copied here and
executed by myst-nb at every build (except with ``-t tutorials_executed_elsewhere``).
"""

from __future__ import annotations

import shutil
import warnings
from pathlib import Path

import dobkit

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent

project = "dobkit"
author = "The dobkit developers"
copyright = "2026, The dobkit developers"
version = release = dobkit.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "numpydoc",
    "myst_nb",
]

# autosummary writes a page per object into generated/; a renamed object must not leave its
# old page behind (Sphinx would warn that it is in no toctree)
shutil.rmtree(HERE / "generated", ignore_errors=True)

# The notebooks stay where users find them (notebooks/); the site gets a fresh copy each build.
_TUTORIALS = HERE / "tutorials"
shutil.rmtree(_TUTORIALS, ignore_errors=True)
_TUTORIALS.mkdir()
for _nb in sorted((ROOT / "notebooks").glob("*.ipynb")):
    shutil.copy2(_nb, _TUTORIALS / _nb.name)

source_suffix = {".rst": "restructuredtext", ".md": "myst-nb", ".ipynb": "myst-nb"}
exclude_patterns = ["_build", "**.ipynb_checkpoints", "README.md"]
templates_path = ["_templates"]

# myst: the pages are Markdown; $...$ math as in the notebooks
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence"]
myst_heading_anchors = 3
# every build executes every notebook; an exception fails the build
nb_execution_mode = "force"
nb_execution_raise_on_error = True
nb_execution_timeout = 600
nb_execution_in_temp = True
nb_kernel_rgx_aliases = {".*": "python3"}
# `-t tutorials_executed_elsewhere` (the test command, whose pytest executes every notebook):
# the tutorials are rendered without outputs; the pages' own code cells still run.
if tags.has("tutorials_executed_elsewhere"):  # noqa: F821 (Sphinx's tags object)
    nb_execution_excludepatterns = ["tutorials/*"]

# API reference: one page per object, numpydoc sections
autosummary_generate = True
autodoc_typehints = "none"  # the signatures are in the docstrings' Parameters
autodoc_member_order = "bysource"
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False
# numpydoc reports a section it cannot parse as a Python warning, which -W does not see
warnings.filterwarnings("error", category=UserWarning, module=r"numpydoc\.docscrape")
# numpydoc links each name of an Attributes section; an inherited attribute's name has more
# than one target (TransferFunction.relative_degree, PlantFamily.relative_degree). A missing
# target is still an error.
suppress_warnings = ["ref.python"]

html_theme = "pydata_sphinx_theme"
html_title = f"dobkit {release}"
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
    "secondary_sidebar_items": ["page-toc"],
}
html_static_path: list[str] = []


def _is_public_base(cls):
    """A base class worth showing: dobkit's public classes and the builtin exceptions."""
    if cls.__name__ in {"ValueError", "ZeroDivisionError"}:
        return True
    module = getattr(cls, "__module__", "")
    private = cls.__name__.startswith("_") or module.startswith("dobkit._response")
    return module.startswith("dobkit") and not private


def _public_bases(app, name, obj, options, bases):
    """Show only the public base classes (not mixins, generics or ``object``)."""
    bases[:] = [b for b in bases if _is_public_base(b)]


def setup(app):
    """Sphinx's hook: register the base-class filter."""
    app.connect("autodoc-process-bases", _public_bases)
