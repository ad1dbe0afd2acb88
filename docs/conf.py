"""Sphinx configuration of the flybyinv documentation site.

Build (from the repository root, with ``pip install -e '.[docs]'``)::

    python -m sphinx -W -b html docs docs/_build/html

Pages are MyST Markdown (the ``docs/*.md`` notes are pages as they are), the API reference is
generated from the numpydoc docstrings (``docs/api/``, one page per package, written below from
each package's public names), and the gallery is built by executing ``examples/``.
"""

from __future__ import annotations

import inspect
import importlib
import os
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
sys.path.insert(0, str(ROOT / "src"))
os.environ.setdefault("MPLBACKEND", "Agg")

import flybyinv  # noqa: E402

project = "flybyinv"
author = "the flybyinv authors"
copyright = "the flybyinv authors"
release = version = flybyinv.__version__

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "numpydoc",
    "sphinx_gallery.gen_gallery",
]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "api/generated/*.examples", "**/.ipynb_checkpoints",
                    "studies/**/results.json", "auto_examples/*.ipynb",
                    "auto_examples/*.py", "auto_examples/*.zip", "auto_examples/*.md5"]

# MyST: heading anchors so the notes' in-page links (#the-2029-plan-...) resolve
myst_heading_anchors = 3
myst_enable_extensions = ["dollarmath", "colon_fence"]
suppress_warnings = ["myst.header"]   # the study notes start at level 2 under their own title

# autodoc / autosummary / numpydoc
autosummary_generate = True
autosummary_imported_members = True
autodoc_default_options = {"members": False}
autodoc_typehints = "none"            # the numpydoc sections say the types, with units
numpydoc_show_class_members = False   # each class page lists its members through autodoc
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False
nitpicky = False

# sphinx-gallery: every script in examples/ is executed and its figures kept. They run in
# seconds (about a minute for all, once numba's on-disk cache is warm: the test suite warms it).
sphinx_gallery_conf = {
    "examples_dirs": str(ROOT / "examples"),
    "gallery_dirs": str(DOCS / "auto_examples"),
    "filename_pattern": os.environ.get("FLYBYINV_GALLERY_PATTERN", r"/.*\.py$"),
    "ignore_pattern": r"__init__\.py",
    "download_all_examples": False,
    "remove_config_comments": True,
    "abort_on_example_error": True,
    "matplotlib_animations": False,
    "within_subsection_order": "FileNameSortKey",
}

html_theme = "pydata_sphinx_theme"
html_title = f"flybyinv {release}"
html_theme_options = {"show_toc_level": 2, "navigation_with_keys": False}
html_static_path: list = []
templates_path = ["_templates"]


# --- the API reference: one page per package from its public names --------------------------

API_PACKAGES = {
    "flybyinv.body": "What the asteroid is: shapes, density models, mass properties.",
    "flybyinv.dynamics": "How it moves: gravity, perturbations, propagation, attitude, spin.",
    "flybyinv.observe": "What an observer records: observations, noise, tracking, files.",
    "flybyinv.observe.measurements": "Instrument measurements: radar, astrometry, photometry, "
                                     "imaging.",
    "flybyinv.invert": "What can be inferred: the estimators and their result types.",
    "flybyinv.interior": "From moments to interiors: hypotheses, tests, density maps.",
    "flybyinv.scenarios": "Scenarios in TOML and the simulation they drive.",
    "flybyinv.campaign": "Noise campaigns, the reproduction and studies.",
    "flybyinv.report": "Tables and figures.",
    "flybyinv.errors": "The exception and warning types.",
}
for _extra in ("flybyinv.studies",):      # packages that may or may not exist in this tree
    try:
        importlib.import_module(_extra)
    except ImportError:
        continue
    API_PACKAGES.setdefault(_extra, "Studies built on the campaign machinery.")


def public_names(modname: str) -> list:
    """The names a package exports: ``__all__``, else its public non-module attributes that
    are defined in flybyinv."""
    mod = importlib.import_module(modname)
    names = getattr(mod, "__all__", None)
    if names is None:
        names = [n for n, v in vars(mod).items() if not n.startswith("_")
                 and not inspect.ismodule(v)
                 and (getattr(v, "__module__", "") or "").startswith("flybyinv")
                 or (not n.startswith("_") and n.isupper())]
    return sorted(n for n in names if not n.startswith("__"))


def _kind(obj) -> str:
    if inspect.isclass(obj):
        return "class"
    if callable(obj):
        return "function"
    return "data"


def write_api_pages(app=None) -> None:
    out = DOCS / "api"
    out.mkdir(exist_ok=True)
    pages = []
    for modname, blurb in API_PACKAGES.items():
        mod = importlib.import_module(modname)
        groups = {"class": [], "function": [], "data": []}
        for n in public_names(modname):
            groups[_kind(getattr(mod, n))].append(n)
        title = f"``{modname}``"
        lines = [title, "=" * len(title), "", blurb, "", f".. automodule:: {modname}",
                 "   :no-members:", "", f".. currentmodule:: {modname}", ""]
        for kind, heading in (("function", "Functions"), ("class", "Classes"),
                              ("data", "Constants")):
            if not groups[kind]:
                continue
            lines += [heading, "-" * len(heading), "", ".. autosummary::",
                      "   :toctree: generated/", "   :nosignatures:", ""]
            lines += [f"   {n}" for n in groups[kind]] + [""]
        page = out / f"{modname}.rst"
        text = "\n".join(lines)
        if not page.exists() or page.read_text() != text:
            page.write_text(text)
        pages.append(modname)
    index = ["API reference", "=============", "",
             "Every public name of flybyinv, generated from its numpydoc docstrings. The "
             "pipeline's verbs are importable from the top level too (``flybyinv.build_body``, "
             "``flybyinv.propagate``, ``flybyinv.observe``, ``flybyinv.invert``, "
             "``flybyinv.load_scenario``, ``flybyinv.simulate``, ``flybyinv.reproduce``); "
             "they are the functions documented in their stage below.", "",
             ".. toctree::", "   :maxdepth: 1", ""] + [f"   {p}" for p in pages] + [""]
    text = "\n".join(index)
    if not (out / "index.rst").exists() or (out / "index.rst").read_text() != text:
        (out / "index.rst").write_text(text)


write_api_pages()
