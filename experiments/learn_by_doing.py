"""Learning by doing on an object no model has seen: campaigns from different priors over the same seeded goals.

For one object and surface (default the new slab on wood), with ``lfd`` commands only:

1. the object's reference pushes: ``lfd collect pushes`` of 150 random 2-12 cm pushes (seed 21, never used for
   goals; 31 for the ball, 32 for the duck) and a push-frame linear model of them (``lfd train-push ... --model
   linear --distance yes``); the same for each object of ``--others``, whose pushes feed the shape prior;
2. ``lfd learn-pushing`` campaigns over the same ``--goals`` goals (``--seed``), each from no experience of
   the object:
   - ``prior``: from the travel prior (the object travels the commanded length), not learning (``--no-update``);
   - ``learning``: from the travel prior, learning from every push;
   - ``shape-prior``: from the shape prior (the ``--others``' pushes, mapped through the shape the cameras
     measure), not learning;
   - ``shape``: from the shape prior, learning;
   - ``own``: from the object's own first ``--own-pushes`` reference pushes (counted as experience), learning;
   - ``reference``: the reference model, not learning.
   Every learning campaign's prior counts as 10 pushes (the default, not tuned).

``--score-priors`` first scores the priors offline on the object's reference pushes (end-point RMSE [m]), and
the shape prior's ridge by leave-one-object-out over the ``--others`` (each predicted from the rest); this is
how the shape prior's ridge was chosen, once, on the study's three objects on wood.

Each campaign writes its own folder (``learning_curve.json/png``, ``report.html``); this script adds
``summary.json`` / ``summary.md`` and ``campaigns.png`` (their curves side by side): per campaign the share
within 3 cm by ground truth and pushes per direct-line count over all goals and over the last 10, with Wilson 95 %
intervals for the shares, the pushes of the object's own experience at the end, and for a learning run the
experience when its last-10 window first reached >= 95 % (if it did).

    python experiments/learn_by_doing.py --object slab --surface wood --goals 10 --seed 0 \\
        --campaigns learning,shape,own --score-priors
    python experiments/learn_by_doing.py --object brick --surface wood --others ball,duck --goals 10 --seed 0 \\
        --campaigns shape,reference --score-priors
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from lfd.learn.rates import wilson_interval

CAMPAIGNS = ("prior", "learning", "shape-prior", "shape", "own", "reference")
#: Seed of an object's random reference pushes (never a goal seed): 21 but for the ball and the duck.
REFERENCE_SEEDS = {"ball": 31, "duck": 32}
STUDY_OBJECTS = ("ball", "duck", "brick")
RIDGES = (0.01, 0.1, 1.0, 10.0, float("inf"))
#: The issue's goal for a learning run over its last 10 goals: the share within 3 cm and pushes per direct line.
GOAL_SHARE, GOAL_RATIO = 0.95, 1.2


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
    """Pushes of experience after the first window of ``window`` goals reaching ``share``."""
    for i in range(len(rows) - window + 1):
        w = rows[i:i + window]
        if sum(bool(r["reached_true"]) for r in w) / window >= share:
            return int(w[-1]["experience_after"])
    return None


def reference_pushes(root: Path, obj: str, surface: str, seed: int, n: int, log: Path) -> Path:
    """The object's random reference pushes (collected if missing) and its linear model (trained if missing)."""
    key = f"{obj}_{surface}"
    pushes = root / "pushes" / f"{key}_reference" / "pushes.h5"
    data = ["--data-dir", str(root)]
    if not (root / "models" / "push" / "reference" / key / key / "model.h5").exists():
        lfd([*data, "collect", "pushes", "--object", obj, "--surface", surface, "--n", str(n), "--distance-range",
             "0.02", "0.12", "--keep-reachable", "--seed", str(seed), "--image-hz", "0", "--record", "end",
             "--out", str(pushes)], log)
        lfd([*data, "train-push", str(pushes), "--features", "push-frame", "--model", "linear", "--distance", "yes",
             "--fit-on", "all", "--out", str(root / "models" / "push" / "reference" / key)], log)
    return pushes


def score_priors(obj_pushes: Path, others: list[Path], own_k: int) -> dict:
    """Offline: end-point RMSE [m] of each prior on the object's reference pushes, and leave-one-object-out
    RMSE of the shape prior per ridge over ``others``."""
    from lfd.io.push_dataset import PushArrays, PushDataset, stack_pushes
    from lfd.learn.push_learning import PushLearner, travel_prior
    from lfd.learn.push_priors import ShapePrior, leave_one_object_out
    from lfd.tasks.ur10.prior_sources import dataset_shape

    def rmse(model, a) -> float:
        return float(np.sqrt(np.mean(np.sum((model.predict(a.start_xy, a.theta, a.distance) - a.end_xy) ** 2, 1))))

    parts, shapes, measured = [], [], {}
    for p in others:
        ds = PushDataset.open(p)
        a = stack_pushes(ds)
        sh = dataset_shape(ds, a.index)
        measured[str(ds.attrs["object"])] = sh.as_dict()
        parts.append(a)
        shapes.append(np.repeat(sh.features()[None], len(a), axis=0))
    pool, f = PushArrays.concat(parts), np.vstack(shapes)
    ds = PushDataset.open(obj_pushes)
    target = stack_pushes(ds)
    tshape = dataset_shape(ds, target.index)
    order = np.argsort(target.index, kind="stable")
    own, rest = target.subset(order[:own_k]), target.subset(order[own_k:])
    out: dict = {"object": str(ds.attrs["object"]), "pushes": len(target), "shape": tshape.as_dict(),
                 "others": measured, "own_pushes": own_k,
                 "rmse_m": {"travel": rmse(travel_prior((0.02, 0.12)), target)}, "loo_rmse_m": {}}
    for ridge in RIDGES:
        name = "pooled" if ridge == float("inf") else f"shape ridge {ridge:g}"
        prior = ShapePrior.fit(pool.start_xy, pool.theta, pool.distance, pool.end_xy, f, pool.object, ridge=ridge)
        out["rmse_m"][name] = rmse(prior.at(tshape.features()), target)
        if len(others) >= 2:
            out["loo_rmse_m"][name] = leave_one_object_out(pool.start_xy, pool.theta, pool.distance, pool.end_xy, f,
                                                           pool.object, ridge)
    learner = PushLearner(travel_prior((0.02, 0.12)))
    learner.add(own.start_xy, own.theta, own.distance, own.end_xy)
    out["rmse_m"][f"own first {own_k} (scored on the other pushes)"] = rmse(learner.model(), rest)
    out["rmse_m"]["travel (scored on the same)"] = rmse(travel_prior((0.02, 0.12)), rest)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--object", default="slab")
    ap.add_argument("--surface", default="wood")
    ap.add_argument("--others", default=None, help="objects of the shape prior [default: the study's, "
                    "but the object]")
    ap.add_argument("--goals", type=int, default=30)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--campaigns", default="prior,learning,reference", help=f"comma list of {', '.join(CAMPAIGNS)}")
    ap.add_argument("--own-pushes", type=int, default=10)
    ap.add_argument("--reference-pushes", type=int, default=150)
    ap.add_argument("--score-priors", action="store_true", help="score the priors offline first")
    ap.add_argument("--parallel", type=int, default=1, help="campaigns run at once")
    ap.add_argument("--summarise-only", action="store_true", help="run nothing: summarise the campaigns' folders "
                    "as they are (a partial campaign is summarised over the goals it ran)")
    ap.add_argument("--root", default="data", help="data root of the lfd commands")
    ap.add_argument("--out", default=None,
                    help="default: <root>/experiments/learn_by_doing/<object>_<surface>_seed<seed>")
    args = ap.parse_args(argv)
    chosen = [c for c in args.campaigns.split(",") if c]
    if bad := [c for c in chosen if c not in CAMPAIGNS]:
        ap.error(f"unknown campaign(s) {bad}; choose from {', '.join(CAMPAIGNS)}")
    others = args.others.split(",") if args.others else [o for o in STUDY_OBJECTS if o != args.object]
    key = f"{args.object}_{args.surface}"
    root = Path(args.root)
    out = Path(args.out or root / "experiments" / "learn_by_doing" / f"{key}_seed{args.seed}")
    out.mkdir(parents=True, exist_ok=True)
    log = out / "commands.log"
    data = ["--data-dir", str(root)]
    # the object's own reference pushes only when a campaign or the scores need them (collecting costs CPU)
    needs_own = args.score_priors or bool({"own", "reference"} & set(chosen))
    pushes = reference_pushes(root, args.object, args.surface, REFERENCE_SEEDS.get(args.object, 21),
                              args.reference_pushes, log) if needs_own else None
    other_pushes = [reference_pushes(root, o, args.surface, REFERENCE_SEEDS.get(o, 21), args.reference_pushes, log)
                    for o in others]
    summary_path = out / "summary.json"
    summary: dict = json.loads(summary_path.read_text()) if summary_path.exists() else {}
    summary.update({"object": args.object, "surface": args.surface, "goals": args.goals, "seed": args.seed,
                    "others": others, "own_pushes": args.own_pushes})
    if args.score_priors:
        assert pushes is not None
        summary["prior_scores"] = score_priors(pushes, other_pushes, args.own_pushes)
        print(json.dumps(summary["prior_scores"]["rmse_m"], indent=1))
    common = ["--object", args.object, "--surface", args.surface, "--goals", str(args.goals), "--seed", str(args.seed)]
    shape = ["--prior", "shape", *(a for p in other_pushes for a in ("--prior-data", str(p)))]
    ref_model = root / "models" / "push" / "reference" / key / key / "model.h5"
    extra = {"prior": ["--no-update"], "learning": [], "shape-prior": [*shape, "--no-update"], "shape": shape,
             "own": ["--prior", "own", "--prior-data", str(pushes), "--own-pushes", str(args.own_pushes)],
             "reference": ["--no-update", "--model", str(ref_model)]}
    argvs = {c: [*data, "learn-pushing", *common, *extra[c], "--out", str(out / c)] for c in chosen}
    pending = [] if args.summarise_only else [c for c in chosen if not _done(out / c, args.goals)]
    procs: list[subprocess.Popen] = []
    for c in pending:
        while len([p for p in procs if p.poll() is None]) >= max(1, args.parallel):
            procs[[p.poll() is None for p in procs].index(True)].wait()
        fh = (out / f"{c}.log").open("a")
        procs.append(subprocess.Popen([sys.executable, "-m", "lfd", *argvs[c]], stdout=fh, stderr=subprocess.STDOUT,
                                      env={**os.environ, "COLUMNS": "160"}))
    if any(p.wait() != 0 for p in procs):
        raise SystemExit(f"a campaign failed; see {out}/<campaign>.log")
    summary.setdefault("commands", {}).update({c: "lfd " + " ".join(a) for c, a in argvs.items()})
    summary.setdefault("campaigns", {})
    lines = ["| campaign | all goals within 3 cm | ratio | last 10 within 3 cm (95 % CI) | ratio | own pushes | "
             "goal met |", "|---|---|---|---|---|---|---|"]
    for c in CAMPAIGNS:
        f = out / c / "learning_curve.json"
        if not f.exists():
            continue
        doc = json.loads(f.read_text())
        rows = doc["goals"]
        s_all, s_last = window_stats(rows), window_stats(rows[-10:])
        entry = {"all": s_all, "last10": s_last, "complete": len(rows) >= args.goals,
                 "experience_end": rows[-1]["experience_after"] if rows else 0, "prior": doc.get("prior", {})}
        if c in ("learning", "shape", "own"):
            entry["pushes_to_95_over_10"] = first_level(rows)
        # the goal over the last 10 goals: >= 95 % within 3 cm and <= 1.2 pushes per direct-line count
        entry["goal_met_last10"] = bool(len(rows) >= 10 and s_last["share"] >= GOAL_SHARE
                                        and s_last["ratio_to_direct"] <= GOAL_RATIO)
        summary["campaigns"][c] = entry
        lo, hi = s_last["share_ci95"]
        lines.append(f"| {c} | {s_all['reached_true']}/{s_all['goals']} | {s_all['ratio_to_direct']:.2f} | "
                     f"{s_last['reached_true']}/{s_last['goals']} ({lo * 100:.0f}-{hi * 100:.0f} %) | "
                     f"{s_last['ratio_to_direct']:.2f} | {entry['experience_end']} | "
                     f"{'yes' if entry['goal_met_last10'] else 'no'} |")
    docs = {c: json.loads((out / c / "learning_curve.json").read_text()) for c in CAMPAIGNS
            if (out / c / "learning_curve.json").exists()}
    if docs:
        from lfd.viz.push_learning_plots import plot_campaigns

        plot_campaigns(docs, out / "campaigns.png")
    summary_path.write_text(json.dumps(summary, indent=1) + "\n")
    (out / "summary.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


def _done(folder: Path, goals: int) -> bool:
    f = folder / "learning_curve.json"
    return f.exists() and len(json.loads(f.read_text())["goals"]) >= goals


if __name__ == "__main__":
    sys.exit(main())
