"""The docs: a short README whose links resolve, results tables that render from the committed files, and pages
free of lab-notebook talk. (``mkdocs build --strict`` in ``.ci/run`` checks the site's own links and navigation.)"""

from __future__ import annotations

import importlib.util
import json
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
PAGES = sorted(DOCS.rglob("*.md"))
PUBLIC = [ROOT / "README.md", ROOT / "CHANGELOG.md", ROOT / "data" / "README.md", ROOT / "experiments" / "README.md"]


def _results_hook():
    spec = importlib.util.spec_from_file_location("results_tables", DOCS / "hooks" / "results_tables.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_readme_is_short_and_its_links_resolve():
    text = (ROOT / "README.md").read_text()
    assert len(text.splitlines()) <= 200
    targets = re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", text) + re.findall(r'src="([^"]+)"', text)
    local = [t for t in targets if "://" not in t]
    assert local, "the README links into the docs"
    missing = [t for t in local if not (ROOT / t).exists()]
    assert not missing, f"README links to missing files: {missing}"


def test_results_tables_render_from_the_committed_files():
    hook = _results_hook()
    sources = json.loads((DOCS / "results" / "sources.json").read_text())
    for name, (source, _renderer) in hook.TABLES.items():
        assert source in sources, f"table {name} reads {source}, which sources.json does not list"
        text = hook.render(name)
        committed = (DOCS / "results" / "data" / f"{source}.json").is_file()
        assert ("| --- |" in text or "|---|" in text) == committed, name
        assert sources[source]["command"] in text


def test_every_results_marker_names_a_known_table():
    hook = _results_hook()
    used = {m for page in PAGES for m in hook.MARKER.findall(page.read_text())}
    assert used, "the results pages use the hook"
    assert used <= set(hook.TABLES), f"unknown tables: {used - set(hook.TABLES)}"
    with pytest.raises(KeyError, match="available"):
        hook.render("no-such-table")


NOTEBOOK_TALK = [
    (re.compile(r"\bissue[s]? \d+", re.I), "issue numbers"),
    # the word, but not the module lfd.tasks.katana.ds.session named in code (`session`, `ds/session.py`)
    (re.compile(r"(?<![`/.])\bsessions?\b(?!`|\.\w)", re.I), "sessions"),
    (re.compile(r"\bload average", re.I), "load averages"),
    (re.compile(r"(?<![\w/])/(?:tmp|work|home|root)/"), "machine paths"),
    (re.compile(r"\b(?=[0-9a-f]*[a-f])(?=[0-9a-f]*[0-9])[0-9a-f]{7,40}\b"), "commit hashes"),
]


@pytest.mark.parametrize("path", PAGES + PUBLIC, ids=lambda p: str(p.relative_to(ROOT)))
def test_pages_carry_no_notebook_talk(path):
    text = path.read_text()
    found = [(what, m.group(0)) for pattern, what in NOTEBOOK_TALK for m in pattern.finditer(text)]
    assert not found, f"{path.relative_to(ROOT)}: {found}"
