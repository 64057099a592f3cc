"""PCA recognition where the blocks really are, over image-set seeds: accuracy and rejection per seed.

For every seed this runs exactly what a user types, on the built-in defaults:

    lfd collect images --seed S --out .../seed_S/images/image_set.h5
    lfd train-pca --images .../seed_S/images/image_set.h5 --out .../seed_S/pca

The default collection takes 10 training images per block on the capture cross and 20 at random table
spots (random position inside the reach annulus and random yaw, the other blocks scattered around, the
arm above the block and its shadow on the table), all under lighting jitter; the test split is taken at
random table spots too: 5 images per block (25 per seed), 5 of an untrained block and 5 of an empty
table spot. Every setting is the command's default, the same for every seed; every seed is reported.

For comparison, the same image sets are also scored with the earlier recogniser settings (grey object
image, one global rejection threshold at 1.0 x the largest training distance):
``lfd train-pca --channels grey --global-threshold --reject-factor 1.0``.

Writes data/experiments/recognition_seeds/{results.json, table.txt} (and per seed the image set and the
models).

    python experiments/recognition_seeds.py [--seeds 0-9] [--no-baseline] [--width 640 --height 480]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from typer.testing import CliRunner

from lfd.cli import app
from lfd.paths import default_data_dir

BASELINE = ["--channels", "grey", "--global-threshold", "--reject-factor", "1.0"]


def _seeds(text: str) -> list[int]:
    out: list[int] = []
    for part in text.split(","):
        if "-" in part:
            a, b = part.split("-")
            out += list(range(int(a), int(b) + 1))
        elif part.strip():
            out.append(int(part))
    return out


def _run(args: list[str]) -> None:
    res = CliRunner().invoke(app, args)
    if res.exit_code != 0:
        raise SystemExit(f"lfd {' '.join(args)} failed:\n{res.output}{res.exception or ''}")


def run_seed(root: Path, seed: int, size: tuple[int, int], baseline: bool) -> dict:
    d = root / f"seed_{seed}"
    images = d / "images" / "image_set.h5"
    t0 = time.perf_counter()
    _run(["collect", "images", "--seed", str(seed), "--out", str(images), "--width", str(size[0]),
          "--height", str(size[1])])
    t1 = time.perf_counter()
    _run(["train-pca", "--images", str(images), "--out", str(d / "pca")])
    t2 = time.perf_counter()
    m = json.loads((d / "pca" / "metrics.json").read_text())
    row = {"seed": seed, "n_test": m["n_test"], "correct": round(m["accuracy"] * m["n_test"]),
           "accuracy": m["accuracy"], "n_reject_test": m["n_reject_test"],
           "rejected": round(m["reject_rate"] * m["n_reject_test"]), "reject_rate": m["reject_rate"],
           "reject_rate_by_label": m["reject_rate_by_label"], "k": m["n_components"],
           "mistakes": m.get("mistakes", []), "collect_s": t1 - t0, "train_s": t2 - t1}
    if baseline:
        _run(["train-pca", "--images", str(images), "--out", str(d / "pca_baseline"), *BASELINE])
        b = json.loads((d / "pca_baseline" / "metrics.json").read_text())
        row["baseline"] = {"accuracy": b["accuracy"], "reject_rate": b["reject_rate"], "k": b["n_components"],
                           "correct": round(b["accuracy"] * b["n_test"]),
                           "rejected": round(b["reject_rate"] * b["n_reject_test"])}
    return row


def table(rows: list[dict]) -> str:
    head = "seed  correct/test  accuracy  rejected/untrained+empty  reject   k  mistakes"
    has_base = all("baseline" in r for r in rows)
    if has_base:
        head += "  |  baseline accuracy  reject"
    lines = [head]
    for r in rows:
        mis = ", ".join(f"{x['true'].replace('block_', '')}->{x['predicted'].replace('block_', '')}"
                        for x in r["mistakes"]) or "-"
        line = (f"{r['seed']:4d}  {r['correct']:7d}/{r['n_test']:<4d}  {r['accuracy']:8.1%}  "
                f"{r['rejected']:14d}/{r['n_reject_test']:<9d}  {r['reject_rate']:6.1%}  {r['k']:2d}  {mis}")
        if has_base:
            line += f"  |  {r['baseline']['accuracy']:17.1%}  {r['baseline']['reject_rate']:6.1%}"
        lines.append(line)
    n = sum(r["n_test"] for r in rows)
    c = sum(r["correct"] for r in rows)
    nr = sum(r["n_reject_test"] for r in rows)
    cr = sum(r["rejected"] for r in rows)
    total = f" all  {c:7d}/{n:<4d}  {c / n:8.1%}  {cr:14d}/{nr:<9d}  {cr / nr:6.1%}"
    if has_base:
        bc = sum(r["baseline"]["correct"] for r in rows)
        br = sum(r["baseline"]["rejected"] for r in rows)
        total += f"                |  {bc / n:17.1%}  {br / nr:6.1%}"
    lines.append(total)
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="0-9", help="e.g. 0-9 or 0,3,5")
    ap.add_argument("--width", type=int, default=640)
    ap.add_argument("--height", type=int, default=480)
    ap.add_argument("--no-baseline", action="store_true", help="skip the earlier-settings comparison")
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    root = args.out or default_data_dir() / "experiments" / "recognition_seeds"
    root.mkdir(parents=True, exist_ok=True)
    rows = []
    for seed in _seeds(args.seeds):
        rows.append(run_seed(root, seed, (args.width, args.height), not args.no_baseline))
        r = rows[-1]
        print(f"seed {seed}: {r['correct']}/{r['n_test']} correct, {r['rejected']}/{r['n_reject_test']} rejected "
              f"(collect {r['collect_s']:.0f} s, train {r['train_s']:.0f} s)", flush=True)
        (root / "results.json").write_text(json.dumps({"rows": rows, "width": args.width, "height": args.height,
                                                       "baseline_options": BASELINE}, indent=1) + "\n")
    text = table(rows)
    print(text)
    (root / "table.txt").write_text(text + "\n")
    n = sum(r["n_test"] for r in rows)
    nr = sum(r["n_reject_test"] for r in rows)
    summary = {"accuracy": sum(r["correct"] for r in rows) / n, "n_test": n,
               "reject_rate": sum(r["rejected"] for r in rows) / nr, "n_reject_test": nr,
               "seeds": [r["seed"] for r in rows]}
    (root / "results.json").write_text(json.dumps({"summary": summary, "rows": rows, "width": args.width,
                                                   "height": args.height, "baseline_options": BASELINE},
                                                  indent=1) + "\n")
    print(f"-> {root}")


if __name__ == "__main__":
    main()
