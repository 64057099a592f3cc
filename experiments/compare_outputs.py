"""Compare the outputs of ``experiments/equivalence.sh`` in two data folders, field by field.

    python experiments/compare_outputs.py BEFORE/data AFTER/data [collect] [lasa] [push] [tower]

Push trials: every attribute but ``wall_s`` and every dataset (JPEG bytes included, NaN equal to NaN). JSON
results (LASA metrics, push-to runs, tower runs): every field but wall/CPU/planning times, load averages and
paths. Prints each difference and ends with ``ALL IDENTICAL`` or ``DIFFERENCES FOUND`` (exit 1).
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path
from typing import Any

import numpy as np

#: Fields that measure time or the machine, not behaviour.
TIMING = re.compile(r"(wall|cpu|load_average|load_avg|realtime_ratio|train_s$|^time_s$|fit_s|planning_s|_ms$"
                    r"|elapsed|per_min|trials_per|date|host)", re.I)
#: Fields that name where files went.
PATHY = re.compile(r"(path|file|out|dir|model$|plot|video|png|log|^models|^calibration|^pca|^pick|^place)$", re.I)
OBJECTS = ("brick_wood", "duck_rubber", "ball_rubber")
PUSH_SETS = ("pushes", "pushes_short", "pushes_nudge")


def diff(a: Any, b: Any, where: str = "", out: list[str] | None = None) -> list[str]:
    """Every difference between two JSON values, as ``path: before vs after`` lines."""
    out = [] if out is None else out
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            if (TIMING.search(str(k)) and not str(k).startswith("sim")) or PATHY.search(str(k)):
                continue
            if k not in a or k not in b:
                out.append(f"{where}/{k}: only in {'after' if k not in a else 'before'}")
            else:
                diff(a[k], b[k], f"{where}/{k}", out)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            out.append(f"{where}: length {len(a)} vs {len(b)}")
        for i, (x, y) in enumerate(zip(a, b, strict=False)):
            diff(x, y, f"{where}[{i}]", out)
    elif a != b and not (isinstance(a, float) and isinstance(b, float) and np.isnan(a) and np.isnan(b)):
        out.append(f"{where}: {a!r} vs {b!r}")
    return out


def compare_json(fa: Path, fb: Path, label: str) -> bool:
    d = diff(json.loads(fa.read_text()), json.loads(fb.read_text()))
    print(f"{label}: {'identical' if not d else f'{len(d)} differences'}")
    for line in d[:15]:
        print("   ", line)
    return not d


def same(x: Any, y: Any) -> bool:
    """Array equality with NaN equal to NaN, element by element for variable-length (object) arrays."""
    x, y = np.asarray(x), np.asarray(y)
    if x.dtype == object or y.dtype == object:
        return x.shape == y.shape and all(same(a, b) for a, b in zip(x.ravel(), y.ravel(), strict=True))
    if x.dtype.kind in "fc" and y.dtype.kind in "fc":
        return bool(np.array_equal(x, y, equal_nan=True))
    return bool(np.array_equal(x, y))


def compare_trials(da: Path, db: Path, label: str = "collect") -> bool:
    """Every trial file of two ``pushes.h5.parts`` folders: attributes but ``wall_s``, and every dataset."""
    import h5py

    fa, fb = sorted(da.glob("trial_*.h5")), sorted(db.glob("trial_*.h5"))
    if [f.name for f in fa] != [f.name for f in fb]:
        print(f"{label}: trial files differ ({len(fa)} vs {len(fb)})")
        return False
    bad = 0
    for x, y in zip(fa, fb, strict=True):
        with h5py.File(x) as A, h5py.File(y) as B:
            ka = {k: v for k, v in A.attrs.items() if k != "wall_s"}
            kb = {k: v for k, v in B.attrs.items() if k != "wall_s"}
            msgs = [f"attr {k}" for k in set(ka) | set(kb) if k not in ka or k not in kb or not same(ka[k], kb[k])]
            names: list[str] = []
            A.visit(names.append)
            msgs += [f"dataset {n}" for n in names
                     if isinstance(A[n], h5py.Dataset) and (n not in B or not same(A[n][()], B[n][()]))]
        if msgs:
            bad += 1
            print(f"   {x.name}: {msgs[:6]}")
    print(f"{label}: {len(fa) - bad}/{len(fa)} trials identical (attributes but wall_s, every dataset)")
    return bad == 0


def main() -> int:
    A, B = Path(sys.argv[1]), Path(sys.argv[2])
    parts = sys.argv[3:] or ["collect", "lasa", "push", "tower"]
    ok = True
    if "collect" in parts:
        ok &= compare_trials(A / "equiv/collect30/pushes.h5.parts", B / "equiv/collect30/pushes.h5.parts")
    if "lasa" in parts:
        ok &= compare_json(A / "equiv/lasa/metrics.json", B / "equiv/lasa/metrics.json", "lasa")
    if "push" in parts:
        for f in sorted((A / "equiv/push_to_eval_seed2").glob("results_*.json")):
            ok &= compare_json(f, B / "equiv/push_to_eval_seed2" / f.name, "push-to " + f.stem)
        for o in OBJECTS:
            for s in PUSH_SETS:
                rel = f"push_planning/{s}/{o}/pushes.h5.parts"
                ok &= compare_trials(A / rel, B / rel, f"{s}/{o}")
    if "tower" in parts:
        ok &= compare_json(A / "equiv/tower_eval/results.json", B / "equiv/tower_eval/results.json", "tower eval")
    print("ALL IDENTICAL" if ok else "DIFFERENCES FOUND")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
