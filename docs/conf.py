"""Sphinx configuration of the satrise-drake documentation.

Build: ``sphinx-build -W -b html docs docs/_build/html`` (with the ``docs`` extra). The
pages are MyST Markdown; the notebook under ``notebooks/`` is executed by myst-nb on every
build; the measured tables and numbers come from ``results/`` through ``_ext/results.py``;
``_ext/pydrake_system.py`` draws the systems' port diagrams.
"""

import os
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "_ext"))
os.environ.setdefault("MPLBACKEND", "Agg")

from satrise_drake import __version__

project = "satrise-drake"
author = "the satrise-drake developers"
copyright = "2026, the satrise-drake developers"
release = version = __version__

extensions = [
    "myst_nb",
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "pydrake_system",
    "results",
]

source_suffix = {".md": "myst-nb", ".ipynb": "myst-nb"}
exclude_patterns = ["_build", "jupyter_execute", "results/**", "**/.ipynb_checkpoints"]
myst_enable_extensions = ["dollarmath", "colon_fence", "deflist"]
myst_heading_anchors = 3

# The notebook runs on every build, so it cannot rot; a failing cell fails the build.
nb_execution_mode = "force"
nb_execution_timeout = 600
nb_execution_raise_on_error = True
nb_execution_show_tb = True

autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_default_options = {"members": True, "show-inheritance": False}
napoleon_google_docstring = True
napoleon_numpy_docstring = False
suppress_warnings = ["myst.header"]

html_theme = "furo"
html_title = f"satrise-drake {release}"
html_static_path = ["_static"]
html_css_files = ["custom.css"]


def _copy_notebook_pages(app, exception):
    """The pages the notebooks write (the Meshcat recording their IFrames show) beside the
    notebooks' HTML."""
    if exception is None and app.builder.format == "html":
        import shutil

        for page in (HERE / "notebooks").glob("*_meshcat.html"):
            target = Path(app.outdir) / "notebooks" / page.name
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(page, target)


def _plain_template_names():
    """A Python system defined as a Drake ``TemplateSystem`` is published under its plain name
    (``SaturatedRiseController = SaturatedRiseController_[None]``), but its class is named
    after the instantiation (``SaturatedRiseController_𝓣float𝓤``), which autodoc would show
    as an alias. Here, for the documentation only, the float class takes its public name."""
    import importlib
    import pkgutil

    import satrise_drake

    for info in pkgutil.walk_packages(satrise_drake.__path__, "satrise_drake."):
        if info.name.endswith("__main__"):
            continue
        module = importlib.import_module(info.name)
        for name, value in vars(module).items():
            if (isinstance(value, type) and value.__module__ == module.__name__
                    and value.__name__.startswith(name + "_\N{MATHEMATICAL BOLD SCRIPT CAPITAL T}")):
                value.__name__ = value.__qualname__ = name


def _skip_template_machinery(app, what, name, obj, skip, options):
    """Leave out the instantiations under their generated names and the template objects
    (each class's docstring says how to take the AutoDiffXd instantiation)."""
    from pydrake.common.cpp_template import TemplateBase

    if "\N{MATHEMATICAL BOLD SCRIPT CAPITAL T}" in name or isinstance(obj, TemplateBase):
        return True
    return None


def _constructor_signature(app, what, name, obj, options, signature, return_annotation):
    """A TemplateSystem's class is built by ``_construct`` (its ``__init__`` takes anything):
    show that signature, without ``self`` and Drake's ``converter``."""
    import inspect

    if what == "class" and signature == "(*args, **kwargs)" and hasattr(obj, "_construct"):
        sig = inspect.signature(obj._construct)
        parameters = [p for n, p in sig.parameters.items() if n not in ("self", "converter")]
        return str(sig.replace(parameters=parameters, return_annotation=sig.empty)), None
    return None


def setup(app):
    _plain_template_names()
    app.connect("autodoc-process-signature", _constructor_signature)
    app.connect("autodoc-skip-member", _skip_template_machinery)
    app.connect("build-finished", _copy_notebook_pages)
