"""Learning by doing on an object no model has seen: three campaigns over the same seeded goals.

For one object and surface (default the new slab on wood), with ``lfd`` commands only:

1. the reference model: ``lfd collect pushes`` of 150 random 2-12 cm pushes (seed 21, never used for goals) and
   ``lfd train-push --features push-frame --model linear --distance yes --fit-on all``;
2. three ``lfd learn-pushing`` campaigns over the same ``--goals`` goals (``--seed``):
   - ``prior``: from the travel prior (no experience of the object), not learning (``--no-update``);
   - ``learning``: from the travel prior, learning from every push (the prior counts as 10 pushes);
   - ``reference``: the reference model, not learning.

Each campaign writes its own folder (``learning_curve.json/png``, ``report.html``); this script adds
``summary.json`` / ``summary.md``: per campaign the share within 3 cm by ground truth and pushes per direct-line
count over all goals and over the last 10, with Wilson 95 % intervals for the shares, and for the learning run
the pushes of its own experience when its last-10 window first reached >= 95 % (if it did).

    python experiments/learn_by_doing.py --object slab --surface wood --goals 30 --seed 0 --parallel 3
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

from lfd.learn.rates import wilson_interval

CAMPAIGNS = ("prior", "learning", "reference")


def lfd(args: list[str], log: Path) -> None:
    """Run one lfd command, its output appended to ``log``; exit on failure."""
    with log.open("a") as fh:
        fh.write("$ lfd " + " ".join(args) + "\n")
        fh.flush()
        code = subprocess.call([sys.executable, "-m", "lfd", *args], stdout=fh, stderr=subprocess.STDOUT,
                               env={**os.environ, "COLUMNS": "160"})
    if code != 0:
        raise SystemExit(f"lfd {' '.join(args[:2])} failed (exit {code}); see {log}")


def window_stats(rows: list[dict]) -> dict:
    ran = [r for r in rows if r["stop_reason"] != "refused" and r["direct_line"]]
    k = sum(bool(r["reached_true"]) for r in rows)
    lo, hi = wilson_interval(k, len(rows))
    ratio = sum(r["pushes"] for r in ran) / sum(r["direct_line"] for r in ran) if ran else float("nan")
    return {"goals": len(rows), "reached_true": k, "share": k / len(rows) if rows else float("nan"),
            "share_ci95": [lo, hi], "ratio_to_direct": ratio}


def first_level(rows: list[dict], window: int = 10, share: float = 0.95) -> int | None:
    """Pushes of experience before the first goal of the first ``window`` goals reaching ``share``."""
    for i in range(len(rows) - window + 1):
        w = rows[i:i + window]
        if sum(bool(r["reached_true"]) for r in w) / window >= share:
            return int(w[-1]["experience_after"])
    return None


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--object", default="slab")
    ap.add_argument("--surface", default="wood")
    ap.add_argument("--goals", type=int, default=30)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--reference-pushes", type=int, default=150)
    ap.add_argument("--parallel", type=int, default=1, help="campaigns run at once")
    ap.add_argument("--root", default="data", help="data root of the lfd commands")
    ap.add_argument("--out", default=None, help="default: <root>/experiments/learn_by_doing/<object>_<surface>")
    args = ap.parse_args(argv)
    key = f"{args.object}_{args.surface}"
    root = Path(args.root)
    out = Path(args.out or root / "experiments" / "learn_by_doing" / key)
    out.mkdir(parents=True, exist_ok=True)
    log = out / "commands.log"
    data = ["--data-dir", str(root)]
    ref_dir = root / "models" / "push" / "reference" / key
    pushes = root / "pushes" / f"{key}_reference" / "pushes.h5"
    if not (ref_dir / key / "model.h5").exists():
        lfd([*data, "collect", "pushes", "--object", args.object, "--surface", args.surface, "--n",
             str(args.reference_pushes), "--distance-range", "0.02", "0.12", "--keep-reachable", "--seed", "21",
             "--image-hz", "0", "--out", str(pushes)], log)
        lfd([*data, "train-push", str(pushes), "--features", "push-frame", "--model", "linear", "--distance", "yes",
             "--fit-on", "all", "--out", str(ref_dir)], log)
    common = ["--object", args.object, "--surface", args.surface, "--goals", str(args.goals), "--seed", str(args.seed)]
    argvs = {"prior": [*data, "learn-pushing", *common, "--no-update", "--out", str(out / "prior")],
             "learning": [*data, "learn-pushing", *common, "--out", str(out / "learning")],
             "reference": [*data, "learn-pushing", *common, "--no-update", "--model", str(ref_dir / key / "model.h5"),
                           "--out", str(out / "reference")]}
    pending = [c for c in CAMPAIGNS if not _done(out / c, args.goals)]
    procs: list[subprocess.Popen] = []
    for c in pending:
        while len([p for p in procs if p.poll() is None]) >= max(1, args.parallel):
            procs[[p.poll() is None for p in procs].index(True)].wait()
        fh = (out / f"{c}.log").open("a")
        procs.append(subprocess.Popen([sys.executable, "-m", "lfd", *argvs[c]], stdout=fh, stderr=subprocess.STDOUT,
                                      env={**os.environ, "COLUMNS": "160"}))
    if any(p.wait() != 0 for p in procs):
        raise SystemExit(f"a campaign failed; see {out}/<campaign>.log")
    summary: dict = {"object": args.object, "surface": args.surface, "goals": args.goals, "seed": args.seed,
                     "commands": {c: "lfd " + " ".join(a) for c, a in argvs.items()}, "campaigns": {}}
    lines = [f"| campaign | all {args.goals} goals within 3 cm | ratio | last 10 within 3 cm (95 % CI) | ratio |",
             "|---|---|---|---|---|"]
    for c in CAMPAIGNS:
        rows = json.loads((out / c / "learning_curve.json").read_text())["goals"]
        s_all, s_last = window_stats(rows), window_stats(rows[-10:])
        summary["campaigns"][c] = {"all": s_all, "last10": s_last}
        lo, hi = s_last["share_ci95"]
        lines.append(f"| {c} | {s_all['reached_true']}/{s_all['goals']} | {s_all['ratio_to_direct']:.2f} | "
                     f"{s_last['reached_true']}/{s_last['goals']} ({lo * 100:.0f}-{hi * 100:.0f} %) | "
                     f"{s_last['ratio_to_direct']:.2f} |")
        if c == "learning":
            summary["campaigns"][c]["pushes_to_95_over_10"] = first_level(rows)
    (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    (out / "summary.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


def _done(folder: Path, goals: int) -> bool:
    f = folder / "learning_curve.json"
    return f.exists() and len(json.loads(f.read_text())["goals"]) >= goals


if __name__ == "__main__":
    sys.exit(main())
