"""Push-trial throughput benchmark: trials/min, CPU s/trial and where a trial's time goes.

What it shows: the same seeded UR-10 push trials (``lfd collect pushes`` through the real collection
task, :func:`lfd.tasks.ur10.collection.collect_pushes`, into a temporary file) run with 1 and/or 2
workers; for each run the wall-clock trials/min (start-up included, as a user sees it) and the CPU
seconds per trial (this process + its workers; the reliable figure on a loaded machine); then one
in-process cProfile pass (process CPU time) over the first ``--profile-n`` trials, split into shares: rendering (MuJoCo
scene update, render and pixel read-back), IK / push planning (everything under ``plan_push``), voxel
filter (``voxel_downsample``), physics (``mj_step``/``mj_forward``/resets) and other. The labels of
every seeded trial (executed / success / slipped / toppled / stuck / skipped, push direction, vision
errors) are stored too, so two code versions can be compared trial for trial (``--compare``).

Writes ``data/benchmarks/push_throughput/<label>.json`` and ``<label>.md`` (merging into an existing
file of that label, so runs with 1 and 2 workers may be made separately), and with ``--compare A B``
``compare_<A>_<B>.json`` / ``.md`` (label agreement, vision error, CPU s/trial and profile shares).

    python benchmarks/push_throughput.py --label after --workers 1 2 --profile-n 10
    # the old code, from a worktree outside the project (the script prints which lfd it imported):
    git worktree add /tmp/lfd_before c19b9c5
    PYTHONPATH=/tmp/lfd_before/src python benchmarks/push_throughput.py --label before --workers 1 2
    python benchmarks/push_throughput.py --compare before after
    # labels trial for trial, each trial from its own seeded placement (no chaining within episodes):
    PYTHONPATH=/tmp/lfd_before/src python benchmarks/push_throughput.py --label before_ep1 --episode-len 1 \
        --workers 1 --profile-n 0
    python benchmarks/push_throughput.py --label after_ep1 --episode-len 1 --workers 1 --profile-n 0
    python benchmarks/push_throughput.py --compare before_ep1 after_ep1
    # trials that record only the start/end poses and labels (no images, joints, tracking or scene clouds):
    python benchmarks/push_throughput.py --label after_end --record end --workers 1 2 --profile-n 10
    python benchmarks/push_throughput.py --compare before after_end
    python benchmarks/push_throughput.py --plans 80      # plan_push closed form vs iterative, 80 random pushes
    # ablation: the new code with the old iterative planner and the old stillness wait
    python benchmarks/push_throughput.py --label ablation_ep1 --episode-len 1 --workers 1 --profile-n 0 \
        --variant iterative-ik+old-still
"""

from __future__ import annotations

import argparse
import cProfile
import json
import os
import pstats
import resource
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

OUT_DIR = Path(__file__).resolve().parents[1] / "data" / "benchmarks" / "push_throughput"
LABEL_KEYS = ("executed", "success", "slipped", "toppled", "stuck", "skipped")
CATEGORIES = ("rendering", "ik_planning", "voxel_filter", "physics", "other")
PHYSICS_BUILTINS = ("mj_step", "mj_forward", "mj_resetData", "mj_resetDataKeyframe")


def _cpu_s() -> float:
    """CPU seconds (user + system) of this process and its waited-for children."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def _config(args: argparse.Namespace, out: Path, workers: int, n: int) -> Any:
    from lfd.tasks.ur10.collection import CollectionConfig

    extra = {"record": args.record} if args.record != "full" else {}  # older code has no record option
    return CollectionConfig(object=args.object, surface=args.surface, n=n, out=str(out), seed=args.seed,
                            workers=workers, episode_len=args.episode_len, **extra).validate()


#: Ablations of the issue-13 changes (in-process runs only): the settings of the push cycle they undo.
VARIANTS = {"as-is": {}, "iterative-ik": {"ik_method": "iterative"}, "old-still": {"still_from_push": False},
            "iterative-ik+old-still": {"ik_method": "iterative", "still_from_push": False}}


def apply_variant(name: str) -> None:
    """Make every push cycle of this process use the settings of variant ``name`` (see VARIANTS)."""
    if not VARIANTS[name]:
        return
    import dataclasses

    import lfd.tasks.ur10.collection.trial as trial

    base = trial.CycleSettings
    trial.CycleSettings = lambda **kw: dataclasses.replace(base(**kw), **VARIANTS[name])  # type: ignore


def _labels(path: Path) -> list[dict[str, Any]]:
    from lfd.io.push_dataset import PushDataset

    rows = []
    for i, a in PushDataset.open(path).trial_attrs().items():
        row: dict[str, Any] = {"index": i, **{k: bool(a.get(k)) for k in LABEL_KEYS}}
        for k in ("theta", "skip_reason", "travelled_m", "vision_err_median_mm", "vision_err_start_mm",
                  "vision_err_end_mm", "settle_s"):
            v = a.get(k)
            row[k] = float(v) if isinstance(v, int | float | np.floating) and not isinstance(v, bool) else v
        row["redrawn"] = len(json.loads(a.get("skipped_attempts", "[]")))
        rows.append(row)
    return rows


def timed_run(args: argparse.Namespace, workers: int) -> dict[str, Any]:
    """One collection of ``args.n`` trials with ``workers`` workers: wall, CPU and the trial labels."""
    from lfd.tasks.ur10.collection import collect_pushes

    with tempfile.TemporaryDirectory(prefix="lfd_push_bench_") as tmp:
        out = Path(tmp) / "pushes.h5"
        cpu0, wall0 = _cpu_s(), time.perf_counter()
        summary = collect_pushes(_config(args, out, workers, args.n))
        wall, cpu = time.perf_counter() - wall0, _cpu_s() - cpu0
        labels = _labels(out)
    load = os.getloadavg()
    return {"workers": workers, "n": args.n, "wall_s": wall, "cpu_s": cpu,
            "trials_per_min_wall": args.n / (wall / 60.0), "cpu_s_per_trial": cpu / args.n,
            "task_trials_per_min": summary.trials_per_min, "loadavg_1_5_15": list(load),
            "vision_median_err_mm": summary.vision_median_err_mm,
            "vision_start_median_err_mm": summary.vision_start_median_err_mm,
            "outcomes": summary.outcomes, "skipped": summary.skipped, "labels": labels}


def _category_times(stats: pstats.Stats) -> tuple[dict[str, float], float, int, list[tuple[str, float]]]:
    """Seconds per category (disjoint by construction), the total, the render count and the top others."""
    raw = stats.stats  # type: ignore[attr-defined]
    total = float(stats.total_tt)  # type: ignore[attr-defined]
    render = physics = planning = voxel = 0.0
    renders = 0
    for (file, _line, name), (_cc, nc, tt, ct, _callers) in raw.items():
        builtin = file == "~"
        if (builtin and (name.startswith("<built-in method mujoco._render.mjr_")
                         or "mjv_updateScene" in name or "mjv_updateCamera" in name)) \
                or (not builtin and "/mujoco/render" in file.replace("\\", "/")):
            render += tt  # self time: rendering's own C calls and the Renderer wrapper
            if builtin and "mjr_render" in name:
                renders += nc
        elif builtin and any(f"mujoco._functions.{f}>" in name for f in PHYSICS_BUILTINS):
            physics += tt
        if not builtin and name == "plan_push" and file.endswith("push_primitive.py"):
            planning += ct  # inclusive: IK, line planning, dome checks (no rendering or stepping inside)
        if not builtin and name == "voxel_downsample":
            voxel += ct
    cats = {"rendering": render, "ik_planning": planning, "voxel_filter": voxel, "physics": physics}
    cats["other"] = max(0.0, total - sum(cats.values()))
    top = sorted(((f"{Path(f).name}:{n}", float(tt)) for (f, _l, n), (_c, _n, tt, _ct, _cl) in raw.items()),
                 key=lambda x: -x[1])[:15]
    return cats, total, renders, top


def profile_run(args: argparse.Namespace) -> dict[str, Any]:
    """The first ``--profile-n`` trials in this process under cProfile: shares per category."""
    from lfd.tasks.ur10.collection import collect_pushes

    n = args.profile_n
    prof = cProfile.Profile(time.process_time)  # CPU time (this process's threads): robust to load
    with tempfile.TemporaryDirectory(prefix="lfd_push_prof_") as tmp:
        cfg = _config(args, Path(tmp) / "pushes.h5", 1, n)
        prof.enable()
        collect_pushes(cfg)
        prof.disable()
    stats = pstats.Stats(prof)
    cats, total, renders, top = _category_times(stats)
    return {"n": n, "profiled_s": total, "profiled_s_per_trial": total / n,
            "seconds": cats, "shares": {k: v / total for k, v in cats.items()},
            "renders_per_trial": renders / n, "top_self_time_s": top}


def compare_planners(args: argparse.Namespace) -> dict[str, Any]:
    """``plan_push`` in closed form vs iterative (mink) on ``args.plans`` seeded random pushes from home."""
    from collections import Counter

    from lfd.tasks.ur10.cell import PushCell
    from lfd.tasks.ur10.push_primitive import PushCommand, plan_push

    ctx = PushCell(_config(args, Path(tempfile.gettempdir()) / "unused.h5", 1, 1).cell_config())
    rng = np.random.default_rng(args.seed)
    pairs: Counter[str] = Counter()
    cpu = {"closed_form": 0.0, "iterative": 0.0}
    try:
        for _ in range(args.plans):
            xy = ctx.scene.random_object_position(rng, args.object)[:2]
            cmd = PushCommand(np.array([xy[0], xy[1], ctx.catalogue.push_z]), float(rng.uniform(-np.pi, np.pi)), 0.10,
                              speed=0.25)
            out = {}
            for method in cpu:
                t0 = time.process_time()
                out[method] = plan_push(ctx.arm, ctx.ik, cmd, q_start=ctx.home, seeds=ctx.push_seeds(cmd.start),
                                        method=method)
                cpu[method] += time.process_time() - t0
            pairs[f"{out['closed_form'].reason or 'ok'} / {out['iterative'].reason or 'ok'}"] += 1
    finally:
        ctx.close()
    res = {"plans": args.plans, "seed": args.seed, "closed_form / iterative": dict(pairs),
           "cpu_ms_per_plan": {k: 1000 * v / args.plans for k, v in cpu.items()}}
    (OUT_DIR / "planners.json").write_text(json.dumps(res, indent=2) + "\n")
    print(json.dumps(res, indent=2))
    return res


def _md_label(label: str, doc: dict[str, Any]) -> str:
    lines = [f"# Push throughput: {label}", "", f"lfd imported from `{doc['lfd_file']}` (git {doc.get('git', '?')}); "
             f"{doc['object']} on {doc['surface']}, seed {doc['seed']}, episodes of {doc.get('episode_len', 10)}", "",
             "| workers | trials | wall s | trials/min (wall) | CPU s/trial | load avg (1 min) |",
             "|---|---|---|---|---|---|"]
    for w, r in sorted(doc.get("runs", {}).items()):
        lines.append(f"| {w} | {r['n']} | {r['wall_s']:.1f} | {r['trials_per_min_wall']:.1f} | "
                     f"{r['cpu_s_per_trial']:.2f} | {r['loadavg_1_5_15'][0]:.1f} |")
    if "profile" in doc:
        p = doc["profile"]
        lines += ["", f"Profile of {p['n']} trials (1 process, cProfile): {p['profiled_s_per_trial']:.2f} s/trial, "
                  f"{p['renders_per_trial']:.0f} renders/trial", "", "| part | share | s/trial |", "|---|---|---|"]
        for k in CATEGORIES:
            lines.append(f"| {k} | {100 * p['shares'][k]:.1f} % | {p['seconds'][k] / p['n']:.3f} |")
    return "\n".join(lines) + "\n"


def _same_number(x: Any, y: Any) -> bool:
    """Two recorded numbers equal to 1e-9 (both NaN or missing counts as equal)."""
    fx = float("nan") if x is None else float(x)
    fy = float("nan") if y is None else float(y)
    return bool((np.isnan(fx) and np.isnan(fy)) or abs(fx - fy) <= 1e-9)


def compare(a: str, b: str) -> dict[str, Any]:
    """Trial-for-trial label agreement and the figures of two labels' results."""
    da = json.loads((OUT_DIR / f"{a}.json").read_text())
    db = json.loads((OUT_DIR / f"{b}.json").read_text())
    out: dict[str, Any] = {"a": a, "b": b, "runs": {}}
    for w in sorted(set(da.get("runs", {})) & set(db.get("runs", {}))):
        la = {r["index"]: r for r in da["runs"][w]["labels"]}
        lb = {r["index"]: r for r in db["runs"][w]["labels"]}
        common = sorted(set(la) & set(lb))
        same_all = [i for i in common if all(la[i][k] == lb[i][k] for k in LABEL_KEYS)]
        per_flag = {k: int(sum(la[i][k] == lb[i][k] for i in common)) for k in LABEL_KEYS}
        counts = {k: [int(sum(la[i][k] for i in common)), int(sum(lb[i][k] for i in common))] for k in LABEL_KEYS}
        same_theta = int(sum(abs((la[i]["theta"] or 0) - (lb[i]["theta"] or 0)) < 1e-9 for i in common))
        end_keys = ("travelled_m", "vision_err_end_mm", "settle_s")
        same_end = sum(all(_same_number(la[i].get(k), lb[i].get(k)) for k in end_keys) for i in common)
        out["runs"][w] = {
            "trials": len(common), "all_flags_equal": len(same_all), "flag_equal": per_flag,
            "flag_counts_a_b": counts, "same_direction": same_theta, "same_travel_end_error_settle": same_end,
            "differing_trials": [i for i in common if i not in same_all],
            "vision_median_err_mm_a_b": [da["runs"][w]["vision_median_err_mm"], db["runs"][w]["vision_median_err_mm"]],
            "vision_start_median_err_mm_a_b": [da["runs"][w]["vision_start_median_err_mm"],
                                               db["runs"][w]["vision_start_median_err_mm"]],
            "trials_per_min_wall_a_b": [da["runs"][w]["trials_per_min_wall"], db["runs"][w]["trials_per_min_wall"]],
            "cpu_s_per_trial_a_b": [da["runs"][w]["cpu_s_per_trial"], db["runs"][w]["cpu_s_per_trial"]],
        }
    if "profile" in da and "profile" in db:
        out["profile_shares_a_b"] = {k: [da["profile"]["shares"][k], db["profile"]["shares"][k]] for k in CATEGORIES}
        out["profile_s_per_trial_a_b"] = {k: [da["profile"]["seconds"][k] / da["profile"]["n"],
                                              db["profile"]["seconds"][k] / db["profile"]["n"]] for k in CATEGORIES}
        out["renders_per_trial_a_b"] = [da["profile"]["renders_per_trial"], db["profile"]["renders_per_trial"]]
    lines = [f"# Push throughput: {a} vs {b}", "",
             "| workers | trials/min wall (a / b) | CPU s/trial (a / b) | all flags equal | same direction | "
             "same travel, end error, wait | success a / b | slipped a / b | vision tracking median mm (a / b) |",
             "|---|---|---|---|---|---|---|---|---|"]
    for w, r in out["runs"].items():
        lines.append(f"| {w} | {r['trials_per_min_wall_a_b'][0]:.1f} / {r['trials_per_min_wall_a_b'][1]:.1f} | "
                     f"{r['cpu_s_per_trial_a_b'][0]:.2f} / {r['cpu_s_per_trial_a_b'][1]:.2f} | "
                     f"{r['all_flags_equal']}/{r['trials']} | {r['same_direction']}/{r['trials']} | "
                     f"{r['same_travel_end_error_settle']}/{r['trials']} | "
                     f"{r['flag_counts_a_b']['success'][0]} / {r['flag_counts_a_b']['success'][1]} | "
                     f"{r['flag_counts_a_b']['slipped'][0]} / {r['flag_counts_a_b']['slipped'][1]} | "
                     f"{r['vision_median_err_mm_a_b'][0]:.2f} / {r['vision_median_err_mm_a_b'][1]:.2f} |")
    if "profile_shares_a_b" in out:
        lines += ["", "| part | share a | share b | s/trial a | s/trial b |", "|---|---|---|---|---|"]
        for k in CATEGORIES:
            sa, sb = out["profile_shares_a_b"][k]
            ta, tb = out["profile_s_per_trial_a_b"][k]
            lines.append(f"| {k} | {100 * sa:.1f} % | {100 * sb:.1f} % | {ta:.3f} | {tb:.3f} |")
        ra, rb = out["renders_per_trial_a_b"]
        lines.append(f"\nrenders per trial: {ra:.0f} / {rb:.0f}")
    (OUT_DIR / f"compare_{a}_{b}.json").write_text(json.dumps(out, indent=2) + "\n")
    (OUT_DIR / f"compare_{a}_{b}.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--label", default="after", help="name of the result file (e.g. before, after)")
    p.add_argument("--object", default="brick")
    p.add_argument("--surface", default="wood")
    p.add_argument("--n", type=int, default=30, help="trials per timed run")
    p.add_argument("--seed", type=int, default=2001)
    p.add_argument("--workers", type=int, nargs="*", default=[1, 2], help="worker counts to time (none: skip)")
    p.add_argument("--episode-len", type=int, default=10,
                   help="trials per episode (1: every trial starts from its own seeded placement, so labels "
                        "compare trial for trial without one trial's end feeding the next)")
    p.add_argument("--profile-n", type=int, default=10, help="trials of the cProfile pass (0: skip)")
    p.add_argument("--record", choices=("full", "end"), default="full",
                   help="what each trial records (end: only the start/end poses and labels; no images, joints, "
                        "tracking or scene clouds)")
    p.add_argument("--variant", choices=list(VARIANTS), default="as-is",
                   help="undo some of the issue-13 changes (ablation; needs --workers 1, runs in this process)")
    p.add_argument("--plans", type=int, default=0,
                   help="only compare plan_push closed form vs iterative on this many random pushes (planners.json)")
    p.add_argument("--compare", nargs=2, metavar=("A", "B"), help="only compare two stored labels")
    args = p.parse_args(argv)
    OUT_DIR.mkdir(parents=True, exist_ok=True)
    if args.compare:
        compare(*args.compare)
        return 0
    if args.plans:
        compare_planners(args)
        return 0
    if args.n < 1 or args.profile_n < 0 or any(w < 1 for w in args.workers):
        p.error("--n must be >= 1, --profile-n >= 0, --workers >= 1")
    if args.variant != "as-is" and any(w != 1 for w in args.workers):
        p.error("--variant needs --workers 1 (the settings are patched in this process only)")
    apply_variant(args.variant)
    import lfd

    lfd_file = str(Path(lfd.__file__).resolve())
    print(f"lfd imported from {lfd_file}", flush=True)
    git = os.popen(f"git -C {Path(lfd_file).parent} rev-parse --short HEAD 2>/dev/null").read().strip()
    path = OUT_DIR / f"{args.label}.json"
    doc: dict[str, Any] = json.loads(path.read_text()) if path.is_file() else {}
    defaults = {"episode_len": 10, "variant": "as-is", "record": "full"}
    same = all(doc.get(k, defaults.get(k)) == v for k, v in (
        ("object", args.object), ("surface", args.surface), ("seed", args.seed), ("episode_len", args.episode_len),
        ("variant", args.variant), ("record", args.record)))
    if not same:
        doc = {}
    doc.update({"label": args.label, "object": args.object, "surface": args.surface, "seed": args.seed,
                "episode_len": args.episode_len, "variant": args.variant, "record": args.record,
                "lfd_file": lfd_file, "git": git, "python": sys.version.split()[0],
                "command": " ".join([os.path.basename(sys.executable), *sys.argv]),
                "pythonpath": os.environ.get("PYTHONPATH", "")})
    doc.setdefault("runs", {})
    for w in args.workers:
        r = timed_run(args, w)
        doc["runs"][str(w)] = r
        print(f"workers {w}: {r['n']} trials in {r['wall_s']:.1f} s wall = {r['trials_per_min_wall']:.1f} trials/min; "
              f"{r['cpu_s_per_trial']:.2f} CPU s/trial (load {r['loadavg_1_5_15'][0]:.1f})", flush=True)
        path.write_text(json.dumps(doc, indent=2, default=float) + "\n")
    if args.profile_n:
        doc["profile"] = profile_run(args)
        pr = doc["profile"]
        print(f"profile of {pr['n']} trials: {pr['profiled_s_per_trial']:.2f} s/trial; " + ", ".join(
            f"{k} {100 * v:.1f} %" for k, v in pr["shares"].items()) + f"; {pr['renders_per_trial']:.0f} renders/trial")
    doc["updated"] = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    path.write_text(json.dumps(doc, indent=2, default=float) + "\n")
    (OUT_DIR / f"{args.label}.md").write_text(_md_label(args.label, doc))
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
