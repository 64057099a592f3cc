"""The package's layers: every import between subpackages points down the order the package docstring states,
so there are no cycles (checked on the source with ast, imports inside functions included)."""

import ast
import re
from pathlib import Path

import lfd

SRC = Path(lfd.__file__).resolve().parent


def _documented_order() -> list[str]:
    """Subpackages in the docstring's list, top first (``- ``lfd.x`` ...`` lines)."""
    return re.findall(r"^- ``lfd\.(\w+)``", lfd.__doc__ or "", flags=re.M)


def _edges() -> set[tuple[str, str, str]]:
    """(importing subpackage, imported subpackage, file) for every ``lfd.*`` import in a subpackage."""
    out = set()
    for f in SRC.rglob("*.py"):
        rel = f.relative_to(SRC).parts
        if len(rel) < 2:
            continue  # top-level modules (errors, validation, ...) are below every subpackage
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("lfd."):
                names = [node.module]
            elif isinstance(node, ast.Import):
                names = [a.name for a in node.names if a.name.startswith("lfd.")]
            else:
                continue
            for name in names:
                target = name.split(".")[1]
                if target != rel[0] and (SRC / target).is_dir():
                    out.add((rel[0], target, "/".join(rel)))
    return out


def test_docstring_lists_every_subpackage():
    packages = sorted(p.name for p in SRC.iterdir() if p.is_dir() and (p / "__init__.py").exists())
    assert sorted(_documented_order()) == packages


def test_imports_point_down_the_documented_order():
    order = _documented_order()[::-1]  # bottom first
    upward = sorted(f"{src}: lfd.{a} imports lfd.{b}" for a, b, src in _edges() if order.index(b) > order.index(a))
    assert not upward, "\n".join(upward)


def test_top_level_modules_import_no_subpackage():
    """``lfd.errors``, ``lfd.validation``, ``lfd.model_files``, ... sit below every subpackage (``__main__``, the
    ``python -m lfd`` entry point, is the one above them all)."""
    for f in SRC.glob("*.py"):
        if f.name == "__main__.py":
            continue
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("lfd."):
                target = node.module.split(".")[1]
                assert not (SRC / target).is_dir(), f"{f.name} imports {node.module}"


def test_the_two_studies_tasks_never_import_each_other():
    """``lfd.tasks.katana`` (the tower practical) and ``lfd.tasks.ur10`` (the push study) share only the layers
    below ``tasks``."""
    studies = ("katana", "ur10")
    crossing = []
    for study in studies:
        for f in (SRC / "tasks" / study).rglob("*.py"):
            for node in ast.walk(ast.parse(f.read_text())):
                names = ([node.module] if isinstance(node, ast.ImportFrom) and node.module else
                         [a.name for a in node.names] if isinstance(node, ast.Import) else [])
                for name in names:
                    for other in studies:
                        if other != study and name.startswith(f"lfd.tasks.{other}"):
                            crossing.append(f"{f.relative_to(SRC)} imports {name}")
    assert (SRC / "tasks" / "katana").is_dir() and (SRC / "tasks" / "ur10").is_dir()
    assert not crossing, "\n".join(crossing)


def test_tasks_holds_only_the_two_studies():
    """Every pipeline module lives in a study's subpackage; ``lfd/tasks/`` itself holds only its ``__init__``."""
    loose = sorted(p.name for p in (SRC / "tasks").glob("*.py") if p.name != "__init__.py")
    assert not loose, f"modules outside lfd.tasks.katana / lfd.tasks.ur10: {loose}"
