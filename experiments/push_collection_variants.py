"""Two collection settings of the pushing section, measured: camera drift and ``--keep-reachable``.

1. **Drift** (the study's drifting Kinects): every depth camera's believed extrinsics perturbed by
   ``--drift-mm`` / ``--drift-deg``; the vision error against ground truth per object on wood
   (median while tracking and at rest), with and without the drift, on the same seeded trials.
2. **Keep reachable**: ball on wood with uniform directions against ``--keep-reachable`` (only
   directions whose expected end point, 15 cm along, stays in the pushable region), on the same
   seeded trials: automatic resets and redrawn (unplannable) directions by reason.

Every run is a real ``collect_pushes`` into ``--out`` (fresh files each time); the figures are the
collections' own summaries. Writes ``results.json`` and ``table.md`` into ``--out``.
Run: ``python experiments/push_collection_variants.py [--drift-n 6] [--reach-n 30] [--workers 2]``.
"""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path
from typing import Any

from lfd.io.metrics import write_metrics
from lfd.tasks.ur10.collection import CollectionConfig, collect_pushes


def _collect(out: Path, name: str, **options: Any) -> dict[str, Any]:
    folder = out / name
    shutil.rmtree(folder, ignore_errors=True)
    folder.mkdir(parents=True)
    summary = collect_pushes(CollectionConfig(out=str(folder / "pushes.h5"), **options))
    m = summary.metrics()
    return {k: m[k] for k in ("trials", "executed", "skipped", "resets", "vision_median_err_mm",
                              "vision_start_median_err_mm", "outcomes")}


def drift_rows(out: Path, n: int, seed: int, workers: int, drift_mm: float, drift_deg: float) -> list[dict]:
    rows = []
    for obj in ("ball", "duck", "brick"):
        for mm, deg in ((0.0, 0.0), (drift_mm, drift_deg)):
            r = _collect(out, f"drift_{obj}_{mm:g}mm", object=obj, surface="wood", n=n, seed=seed,
                         workers=workers, episode_len=n, drift_mm=mm, drift_deg=deg)
            rows.append({"object": obj, "drift_mm": mm, "drift_deg": deg, **r})
            print(f"  {obj}: drift {mm:g} mm / {deg:g} deg -> vision error {r['vision_median_err_mm']:.1f} mm "
                  f"tracking, {r['vision_start_median_err_mm']:.1f} mm at rest ({r['trials']} trials)")
    return rows


def reach_rows(out: Path, n: int, seed: int, workers: int) -> list[dict]:
    rows = []
    for keep in (False, True):
        r = _collect(out, f"reach_{'keep' if keep else 'uniform'}", object="ball", surface="wood", n=n,
                     seed=seed, workers=workers, keep_reachable=keep)
        redrawn = sum(r["skipped"].values())
        rows.append({"keep_reachable": keep, "redrawn": redrawn, **r})
        print(f"  keep_reachable={keep}: automatic resets {r['resets']}, redrawn directions {redrawn} "
              f"{r['skipped']}")
    return rows


def table(drift: list[dict], reach: list[dict]) -> str:
    lines = ["| object (wood) | drift | vision error tracking [mm] | at rest [mm] |", "|---|---|---|---|"]
    lines += [f"| {r['object']} | {r['drift_mm']:g} mm / {r['drift_deg']:g} deg | "
              f"{r['vision_median_err_mm']:.1f} | {r['vision_start_median_err_mm']:.1f} |" for r in drift]
    lines += ["", "| ball on wood | automatic resets | redrawn directions | by reason |", "|---|---|---|---|"]
    lines += [f"| {'--keep-reachable' if r['keep_reachable'] else 'uniform'} | {r['resets']} | {r['redrawn']} | "
              f"{', '.join(f'{k} {v}' for k, v in sorted(r['skipped'].items()))} |" for r in reach]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--drift-n", type=int, default=6, help="trials per object and drift setting")
    ap.add_argument("--drift-mm", type=float, default=5.0)
    ap.add_argument("--drift-deg", type=float, default=0.3)
    ap.add_argument("--reach-n", type=int, default=30, help="ball-on-wood trials per direction mode")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=Path("data/experiments/push_collection_variants"))
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    print("camera drift:")
    drift = drift_rows(args.out, args.drift_n, args.seed, args.workers, args.drift_mm, args.drift_deg)
    print("keep reachable:")
    reach = reach_rows(args.out, args.reach_n, args.seed, args.workers)
    md = table(drift, reach)
    (args.out / "table.md").write_text(md)
    write_metrics(args.out / "results.json", {"seed": args.seed, "drift": drift, "keep_reachable": reach})
    print(md)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
