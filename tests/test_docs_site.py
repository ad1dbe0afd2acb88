"""The documentation site's sources: the API reference covers the public names, every page is
reachable, and no page links outside the repository (the build itself: ``.ci/run``)."""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

import pytest

DOCS = Path(__file__).resolve().parents[1] / "docs"


@pytest.fixture(scope="module")
def conf():
    spec = importlib.util.spec_from_file_location("flybyinv_docs_conf", DOCS / "conf.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)            # writes docs/api/*.rst (ignored by git)
    return mod


def test_api_reference_documents_the_public_names(conf):
    import flybyinv

    pages = {name: (DOCS / "api" / f"{name}.rst").read_text() for name in conf.API_PACKAGES}
    listed = {(mod, line.strip()) for mod, text in pages.items()
              for line in text.splitlines() if line.startswith("   ") and not
              line.strip().startswith(":")}
    for mod, name in [("flybyinv.invert", "invert_inertia"), ("flybyinv.invert",
                      "invert_com_offset"), ("flybyinv.dynamics", "propagate"),
                      ("flybyinv.observe", "observe"), ("flybyinv.body", "build_body"),
                      ("flybyinv.scenarios", "load_scenario")]:
        assert (mod, name) in listed, f"{mod}.{name} missing from the API reference"
    # every stage's __all__ is there in full, and the top-level verbs are documented in a stage
    for mod in ("flybyinv.body", "flybyinv.dynamics", "flybyinv.observe", "flybyinv.invert",
                "flybyinv.interior", "flybyinv.scenarios"):
        missing = set(importlib.import_module(mod).__all__) - {n for m, n in listed if m == mod}
        assert not missing, f"{mod}: {sorted(missing)} not in the API reference"
    for verb, stage in flybyinv._VERBS.items():
        assert (stage, verb) in listed, f"flybyinv.{verb} ({stage}) not in the API reference"


def test_every_markdown_page_is_in_a_toctree():
    index = (DOCS / "index.md").read_text() + (DOCS / "studies" / "index.md").read_text()
    for page in DOCS.glob("*.md"):
        if page.stem != "index":
            assert re.search(rf"^{re.escape(page.stem)}$", index, re.MULTILINE), page.name
    for page in (DOCS / "guide").glob("*.md"):
        assert f"guide/{page.stem}" in index, page.name


def test_no_page_links_outside_the_repository():
    bad = []
    for page in DOCS.rglob("*.md"):
        if "_build" in page.parts:
            continue
        text = re.sub(r"`[^`]*`", "", page.read_text())       # not in code
        for target in re.findall(r"\]\(([^)#\s]+)", text):
            if target.startswith(("http://", "https://", "mailto:", "auto_examples/")):
                continue                                         # the gallery is generated
            resolved = (page.parent / target).resolve()
            if DOCS.parent.resolve() not in resolved.parents or not resolved.exists():
                bad.append(f"{page.relative_to(DOCS)} -> {target}")
    assert not bad, bad
