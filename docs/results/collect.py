"""Copy the results files the experiments wrote under data/ into docs/results/data/ for the docs site.

The results pages render their tables at build time from the JSON files in ``docs/results/data/``
(``docs/hooks/results_tables.py``). Those files are committed; this script refreshes them from a data
folder after rerunning the commands listed in ``docs/results/sources.json``::

    python docs/results/collect.py                      # from $LFD_DATA or ./data
    python docs/results/collect.py --data /other/data   # another data folder
    python docs/results/collect.py lasa=path/to/metrics.json   # one file from anywhere

A source whose file does not exist is reported and left as it is. Absolute paths inside a file that point into a
data folder are written relative to it (``/anywhere/data/pca`` -> ``data/pca``), so no machine path is committed;
every other value is copied as it is. Prints what it copied.
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
SOURCES = HERE / "sources.json"
TARGET = HERE / "data"


def _relative_paths(value: Any) -> Any:
    """``value`` with every absolute path string into a ``data/`` folder made relative to that folder."""
    if isinstance(value, dict):
        return {k: _relative_paths(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_relative_paths(v) for v in value]
    if isinstance(value, str) and value.startswith("/") and "/data/" in value:
        return "data/" + value.split("/data/", 1)[1]
    return value


def main() -> int:
    sources = json.loads(SOURCES.read_text())
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", type=Path, default=Path(os.environ.get("LFD_DATA", "data")),
                    help="data folder the experiments wrote to [default: $LFD_DATA or ./data]")
    ap.add_argument("overrides", nargs="*", metavar="NAME=PATH",
                    help=f"take NAME from PATH instead; names: {', '.join(sources)}")
    args = ap.parse_args()
    chosen = {name: args.data / spec["path"] for name, spec in sources.items()}
    for item in args.overrides:
        name, sep, path = item.partition("=")
        if not sep or name not in sources:
            ap.error(f"unknown result '{item}'; available: {', '.join(sources)} (as NAME=PATH)")
        chosen[name] = Path(path)
    if args.overrides:  # only the named ones
        chosen = {n: p for n, p in chosen.items() if n in {o.partition("=")[0] for o in args.overrides}}
    TARGET.mkdir(parents=True, exist_ok=True)
    for name, src in chosen.items():
        if not src.is_file():
            print(f"{name}: {src} not found (run: {sources[name]['command']}); kept as it is")
            continue
        doc = _relative_paths(json.loads(src.read_text()))
        (TARGET / f"{name}.json").write_text(json.dumps(doc, indent=1) + "\n")
        print(f"{name}: {src} -> {TARGET / (name + '.json')}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
