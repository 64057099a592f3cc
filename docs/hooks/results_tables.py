"""MkDocs hook: render the results tables from the committed results files at build time.

A page writes ``<!-- lfd-results: NAME -->``; the hook replaces it with the table NAME, computed from
``docs/results/data/<file>.json`` (copied there from ``data/`` by ``docs/results/collect.py``), followed
by the command that writes the file. A results file that is not there yet gives a note with that command
instead of a table, so the site still builds. An unknown NAME is an error (the build fails).
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

RESULTS = Path(__file__).resolve().parents[1] / "results"
MARKER = re.compile(r"<!-- lfd-results: ([a-z0-9_-]+) -->")


def _load(name: str) -> Any | None:
    path = RESULTS / "data" / f"{name}.json"
    return json.loads(path.read_text()) if path.is_file() else None


def _f(value: Any, digits: int = 2) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return str(value)
    return f"{value:.{digits}f}"


def _table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines)


# --- one renderer per table: results file -> Markdown ------------------------------------------------


def lasa_summary(d: dict) -> str:
    s = d["summary"]
    rows = [["published SEDS baseline (20 shapes, 10 runs)", _f(s["baseline_mean_rmse_test"]),
             _f(s["baseline_mean_edot_test"], 3), _f(s["baseline_mean_dtwd_test"], 0), "-", "-", "-", "-"]]
    for key, label in (("seds", "SEDS"), ("lpvds", "LPV-DS")):
        m = s.get(key)
        if m:
            rows.append([label, _f(m["mean_rmse_test"]), _f(m["mean_edot_test"], 3), _f(m["mean_dtwd_test"], 0),
                         f"{m['stable_models']}/{m['n_shapes']}", _f(m["min_stable_fraction"]),
                         f"{_f(m['median_train_s'])} / {_f(m['median_train_cpu_s'])}", _f(m["max_speed_multiple"])])
    for key, label in (("published_seds_26_shapes", "published SEDS (26 shapes)"),
                       ("published_lpvds_26_shapes", "published P-QLF LPV-DS (26 shapes)")):
        if key in s:
            p = s[key]
            rows.append([label, _f(p["rmse_test"]), _f(p["edot_test"], 3), _f(p["dtwd_test"], 0),
                         "-", "-", "-", "-"])
    return _table(["learner", "mean RMSE test", "mean e_dot test", "mean DTWD test", "stable models",
                   "arriving rollouts (min)", "median fit wall / CPU [s]", "speed x (max)"], rows)


def lasa_shapes(d: dict) -> str:
    seds = {r["shape"]: r for r in d["shapes"].get("seds", [])}
    lpv = {r["shape"]: r for r in d["shapes"].get("lpvds", [])}
    rows = []
    for shape in sorted(set(seds) | set(lpv), key=str.lower):
        row = [shape]
        for r in (seds.get(shape), lpv.get(shape)):
            if r is None:
                row += ["-"] * 6
            else:
                row += [str(r["K"]), _f(r["rmse_test"]), _f(r["edot_test"], 3), _f(r["dtwd_test"], 0),
                        _f(r["train_s"]), _f(r["speed_multiple"])]
        uncapped = lpv.get(shape, {}).get("speed_multiple_uncapped")
        rows.append([*row, _f(uncapped)])
    return _table(["shape", "SEDS K", "RMSE", "e_dot", "DTWD", "fit [s]", "speed x",
                   "LPV-DS K", "RMSE", "e_dot", "DTWD", "fit [s]", "speed x", "speed x (no cap)"], rows)


def foundation(d: dict) -> str:
    rows = []
    for key, label, rtf in (("katana", "Katana (top-down + yaw)", "rtf_katana"), ("ur10", "UR-10 (6-D)", "rtf_ur10")):
        m = d[key]
        rows.append([label, f"{_f(m['ik_ms_median'])} ms", f"{_f(m['ik_ms_p95'])} ms",
                     f"{round(m['success_rate'] * m['targets'])}/{m['targets']}", f"{m['max_pos_err_mm']:.1e} mm",
                     f"{m['max_ori_err_deg']:.1e} deg", _f(d[rtf], 0)])
    return _table(["arm", "IK median", "IK p95", "success", "max position error", "max orientation error",
                   "real-time factor"], rows)


def gmr(d: dict) -> str:
    rows = [[name, f"{_f(t * 1e3, 1)} ms" if t >= 1e-3 else f"{_f(t * 1e6, 1)} us"]
            for name, t in d["seconds"].items()]
    rows.append(["largest difference between the two", f"{d['max_abs_diff']:.1e}"])
    return _table([f"GMR, K = {d['K']}, 3-D in / 3-D out ({d['n']} batch queries)", "time"], rows)


def _tower_rows(runs: list[dict]) -> list[list[str]]:
    return [[str(m["seed"]), f"{m['recognised_correctly']}/{len(m['objects'])}", f"{m['stacked']}/{m['planned']}",
             _f(m.get("stacked_fraction")), _f(m["height_m"] * 100, 1), _f(bool(m["stood"])), m["failure"] or "-",
             _f(m["sim_time_s"], 0), _f(m["wall_time_s"], 0), _f(m["cpu_time_s"], 1)] for m in runs]


def tower_summary(d: dict) -> str:
    rows = []
    for strategy, s in d["summary"].items():
        failures = ", ".join(f"{k} {v}" for k, v in s["failures"].items()) or "-"
        rows.append([strategy, f"{s['full_towers']}/{s['runs']}", f"{s['stood']}/{s['runs']}", _f(s["mean_stacked"], 1),
                     _f(s["mean_height_m"] * 100, 1), f"{s['recognised_correctly']}/{s['blocks_seen']}",
                     f"{_f(s['median_wall_s'], 1)} / {_f(s['median_sim_s'], 1)}", _f(s["median_wall_over_sim"], 3),
                     _f(s["median_cpu_over_sim"], 3), failures])
    return _table(["strategy", "full towers stood 5 s", "towers that stood", "mean stacked", "mean height [cm]",
                   "recognised correctly", "median wall / sim [s]", "wall / sim", "CPU / sim", "failures"], rows)


def tower_runs(d: dict) -> str:
    parts = []
    for strategy, runs in d["runs"].items():
        parts.append(f"**Strategy `{strategy}`**\n")
        parts.append(_table(["seed", "recognised correctly", "stacked / planned", "stacked fraction", "height [cm]",
                             "stood 5 s",
                             "failure", "simulated [s]", "wall [s]", "CPU [s]"], _tower_rows(runs)))
        parts.append("")
    return "\n".join(parts)


def tower_kinds(d: dict) -> str:
    """One row per strategy and disturbance of a tower evaluation: full towers with the 95 % Wilson interval,
    stacked fraction, simulated and CPU time, disturbances noticed, untrained objects left alone, failures."""
    rows = []
    for key, s in d["summary"].items():
        lo, hi = s["full_rate_ci95"]
        failures = ", ".join(f"{k} {v}" for k, v in s["failures"].items()) or "-"
        noticed = (f"{s.get('disturbances_noticed', 0)}/{s.get('disturbances_applied', 0)}"
                   if s.get("disturbances_applied") else "-")
        alone = f"{s['untrained_left_alone']}/{s['with_untrained']}" if s.get("with_untrained") else "-"
        rows.append([key, f"{s['full_towers']}/{s['runs']} [{lo * 100:.0f}-{hi * 100:.0f} %]",
                     _f(s["mean_stacked_fraction"], 3), _f(s["median_sim_s"], 1), _f(s["median_cpu_over_sim"], 3),
                     noticed, alone, failures])
    return _table(["strategy + disturbance", "full towers stood 5 s [95 % CI]", "mean stacked fraction",
                   "median simulated [s]", "median CPU / simulated", "disturbances noticed / applied",
                   "untrained object left alone", "failures"], rows)


def tower_failed_runs(d: dict) -> str:
    """Every build of a tower evaluation that was not a full tower: scene, blocks stacked, the failure."""
    rows = [[key, str(m["seed"]), f"{m['stacked']}/{m['planned']}", m["failure"] or "-",
             (m.get("failure_reason") or "-").replace("|", "/")]
            for key, runs in d["runs"].items() for m in runs if not m["full_tower"]]
    if not rows:
        return "Every build was a full tower."
    return _table(["strategy + disturbance", "scene", "stacked / planned", "failure", "reason"], rows)


def tower_phases(d: dict) -> str:
    """Median simulated time per phase of a build, per strategy (results files that record phases)."""
    rows = []
    names: list[str] = []
    for strategy, s in d["summary"].items():
        ph = s.get("median_phase_s") or {}
        names = names or list(ph)
        rows.append([strategy, *(_f(ph.get(n), 1) for n in names), _f(s["median_sim_s"], 1)])
    return _table(["strategy", *names, "total"], rows) if names else "(no phase times in this results file)"


def push_to_eval(d: dict) -> str:
    rows = []
    for r in d["per_object_planner"].values():
        stops = ", ".join(f"{k} {v}" for k, v in sorted(r["stop_reasons"].items()))
        rows.append([r["object"], r["surface"], r["planner"], str(r["runs"]),
                     f"{r['reached_true']} ({r['reached_true_share'] * 100:.0f} %)", str(r["reached_vision"]),
                     _f(r["mean_pushes"]), _f(r["mean_direct_line"]),
                     f"{_f(r['ratio_mean_pushes_to_direct'])} / {_f(r['ratio_reached'])}",
                     f"{_f(r['median_err_true_cm'], 1)} / {_f(r['p90_err_true_cm'], 1)}", stops])
    o = d["overall"]
    share = o.get("reached_true_share")
    rows.append(["**all**", "", "", str(o["runs"]),
                 f"**{o['reached_true']} ({share * 100:.1f} %)**" if share is not None else str(o["reached_true"]),
                 "", "", "", f"{_f(o.get('ratio_mean_pushes_to_direct'))} (all)", "", ""])
    tol = d.get("tolerance_m", 0.03) * 100
    return _table(["object", "surface", "planner", "runs", f"within {tol:.0f} cm (true)",
                   f"within {tol:.0f} cm (vision)", "mean pushes", "mean direct line", "ratio (all / reached)",
                   "median / p90 error [cm]", "stops"], rows)


def push_collection(d: dict) -> str:
    outcomes = ", ".join(f"{k} {v}" for k, v in d["outcomes"].items())
    skipped = ", ".join(f"{k} {v}" for k, v in d["skipped"].items()) or "-"
    rows = [["object / surface", f"{d['object']} / {d['surface']}"],
            ["trials (executed)", f"{d['trials']} ({d['executed']})"],
            ["outcomes", outcomes], ["automatic resets", str(d["resets"])], ["redrawn directions", skipped],
            ["trials per minute (wall)", f"{_f(d['trials_per_min'], 1)} with {d['workers']} worker(s)"],
            ["vision median error, tracking / at rest", f"{_f(d['vision_median_err_mm'])} / "
             f"{_f(d['vision_start_median_err_mm'])} mm"]]
    return _table(["figure", "measured"], rows)


def push_floor(d: dict) -> str:
    rows = []
    for key, m in d["pairs"].items():
        for dist, f in m["by_distance"].items():
            if dist == "all":
                continue
            lo, hi = f["floor_ci95_m"]
            rows.append([key.replace("_", " / "), f"{float(dist) * 100:.0f} cm", f"{f['groups']} x {m['repeats']}",
                         f"{_f(f['floor_m'] * 1000, 1)} [{_f(lo * 1000, 1)}..{_f(hi * 1000, 1)}]",
                         f"{_f(f['along_m'] * 1000, 1)} / {_f(f['across_m'] * 1000, 1)}",
                         f"{_f(f['vision_err_start_median_m'] * 1000, 1)} / "
                         f"{_f(f['vision_err_end_median_m'] * 1000, 1)}",
                         _f(f["start_spread_true_m"] * 1000, 1), _f(f["travel_mean_m"] * 100, 1),
                         _f(f["extrapolation_rmse_m"] * 1000, 1), _f(f["floor_over_extrapolation"])])
    return _table(["pair", "push", "states x repeats", "floor mm [95 % CI]", "along / across mm",
                   "vision error start / end, median mm", "start spread mm", "mean travel cm",
                   "extrapolation RMSE mm", "floor / extrapolation"], rows)


def _ci(v: list, scale: float = 100.0) -> str:
    """A 95 % interval ``[lo..hi]``, scaled (metres to cm by default)."""
    return f"[{_f(v[0] * scale)}..{_f(v[1] * scale)}]"


def push_heldout(d: dict) -> str:
    rows = []
    for key, r in d["pairs"].items():
        m = r["models"]
        b = m[r["best_by_cv"]]
        rows.append([key.replace("_", " / "), f"{r['n_train']} / {r['n_test']}", r["best_by_cv"],
                     f"{_f(b['rmse_m'] * 100)} {_ci(b['rmse_ci_m'])}",
                     f"{_f(m['extrapolation']['rmse_m'] * 100)} {_ci(m['extrapolation']['rmse_ci_m'])}",
                     f"{_f(m['mean-travel']['rmse_m'] * 100)} {_ci(m['mean-travel']['rmse_ci_m'])}",
                     f"{_f(b['ratio_to_reference'])} {_ci(b['ratio_ci'], 1.0)}",
                     f"{_f(b['nmse'])} {_ci(b['nmse_ci'], 1.0)}",
                     _f(r.get("floor_m", float("nan")) * 100), _f(r.get("best_over_floor"), 1)])
    return _table(["pair", "train / test pushes", "best (5-fold CV on train)", "RMSE cm [95 % CI]",
                   "extrapolation cm", "mean travel cm", "best / extrapolation", "NMSE (push frame)",
                   "floor (10 cm) cm", "best / floor"], rows)


def push_physics(d: dict) -> str:
    rows = []
    for key, r in d["pairs"].items():
        m = r["models"]
        b = m[r["best_by_cv"]]
        p, q, o = m["limit-surface"], m["limit-surface/no-yaw"], m["limit-surface+offset"]
        below = r.get("best_ci_disjoint_from_limit-surface") and b["rmse_m"] < p["rmse_m"]
        rows.append([key.replace("_", " / "), f"{_f(p['rmse_m'] * 100)} {_ci(p['rmse_ci_m'])}",
                     f"{_f(q['rmse_m'] * 100)} {_ci(q['rmse_ci_m'])}",
                     f"{_f(o['rmse_m'] * 100)} {_ci(o['rmse_ci_m'])} ({_f(r['along_offset_m'] * 100, 1)})",
                     f"{_f(p['nmse'])} / {_f(o['nmse'])}", f"{_f(p['ratio_to_reference'])} {_ci(p['ratio_ci'], 1.0)}",
                     _f(p.get("over_floor"), 1), f"{_f(b['rmse_m'] * 100)} {_ci(b['rmse_ci_m'])}", _f(bool(below))])
    return _table(["pair", "limit-surface cm [95 % CI]", "yaw unknown cm", "+ travel offset cm (offset cm)",
                   "NMSE limit-surface / + offset", "limit-surface / extrapolation", "limit-surface / floor",
                   "best learned cm", "best below limit-surface (CIs disjoint)"], rows)


def push_features(d: dict) -> str:
    pairs = {k: r for k, r in d["pairs"].items() if "features_vs_none" in r}
    if not pairs:
        return "No feature study in this results file."
    names = list(next(iter(pairs.values()))["features_vs_none"])
    rows = []
    for key, r in pairs.items():
        f = r["features_vs_none"]
        cells = []
        for n in names:
            lo, hi = f[n]["ratio_ci"]
            cells.append(f"{_f(f[n]['rmse_m'] * 100)} ({_f(f[n]['ratio_to_reference'])} [{_f(lo)}..{_f(hi)}])")
        rows.append([key.replace("_", " / ")] + cells + [_f(r.get("floor_m", float("nan")) * 100)])
    head = ["pair"] + [n.removeprefix("feat:").replace("+", " + ") for n in names] + ["floor cm"]
    return _table(head, rows)


def push_learning_curve(d: dict) -> str:
    rows = []
    for key, r in d["pairs"].items():
        learned = next(c for k, c in r["curves"].items() if k.startswith("learned"))
        mt, off = r["curves"]["mean-travel"], r["curves"]["limit-surface+offset"]
        rows.append([key.replace("_", " / "), r["best"], str(r["n_train"]),
                     " / ".join(_f(v * 100) for v in learned["rmse"]),
                     f"{_f(mt['rmse'][0] * 100)} / {_f(mt['rmse'][-1] * 100)}",
                     f"{_f(off['rmse'][0] * 100)} / {_f(off['rmse'][-1] * 100)}",
                     _f(r["flat"]["limit-surface"] * 100), _f(r["flat"]["extrapolation"] * 100),
                     _f((r.get("floor_m") or float("nan")) * 100),
                     str(r["crossing_label"] if not isinstance(r["crossing_label"], float)
                         else f"{r['crossing_label']:.0f}"),
                     str(r["crossing_vs_offset_label"] if not isinstance(r["crossing_vs_offset_label"], float)
                         else f"{r['crossing_vs_offset_label']:.0f}"),
                     "-" if not r.get("nearest_yaw") else
                     f"{_f(r['nearest_yaw']['side_correlation'])} ({_f(r['nearest_yaw']['median_gap_deg'], 1)} deg)"])
    sizes = next(iter(d["pairs"].values()))["sizes"]
    return _table(["pair", "learned model", "training pushes",
                   f"learned cm at {', '.join(str(s) for s in sizes[:-1])}, all",
                   "mean travel cm (10 / all)", "limit-surface + offset cm (10 / all)", "limit-surface cm",
                   "extrapolation cm", "floor cm", "learned passes limit-surface at",
                   "learned passes limit-surface + offset (all pushes) at",
                   "nearest-yaw sideways correlation (median yaw gap)"], rows)


#: name in the marker -> (results file in docs/results/data/, renderer)
LEARN_BY_DOING_LABELS = {
    "prior": "the travel prior, not learning", "learning": "learning from the travel prior",
    "shape-prior": "the shape prior (other objects), not learning", "shape": "learning from the shape prior",
    "own": "learning from the object's own first pushes",
    "reference": "150 random pushes of the object (reference), not learning"}


def _campaigns(d: dict) -> list[tuple[str, dict, list[str]]]:
    """(key, campaign, its common cells: label, goals reached, pushes per direct line, the last 10 with their
    interval and pushes per direct line) of each campaign of a learning-by-doing summary, in label order."""
    out = []
    for key, label in LEARN_BY_DOING_LABELS.items():
        c = d["campaigns"].get(key)
        if c is None:
            continue
        a, last = c["all"], c["last10"]
        lo, hi = last["share_ci95"]
        out.append((key, c, [label, f"{a['reached_true']}/{a['goals']}", _f(a["ratio_to_direct"]),
                             f"{last['reached_true']}/{last['goals']} ({lo * 100:.0f}-{hi * 100:.0f} %)",
                             _f(last["ratio_to_direct"])]))
    return out


def learn_by_doing(d: dict) -> str:
    rows = []
    for key, c, cells in _campaigns(d):
        own = c.get("experience_end", "")
        if key in ("prior", "shape-prior", "reference"):
            own = f"({own} made, not learned)"
        rows.append([*cells, str(own)])
    head = [f"{d['object']} on {d['surface']}, seed {d['seed']}", f"all {d['goals']} goals within 3 cm",
            "pushes / direct line", "last 10 within 3 cm (95 % CI)", "pushes / direct line (last 10)",
            "own pushes at the end"]
    return _table(head, rows)


def learn_by_doing_goal(d: dict) -> str:
    """The campaigns as above, with whether each met the goal over its last 10 goals (>= 95 % within 3 cm at
    <= 1.2 pushes per direct-line count) and, for a learning run, the pushes of its own it took."""
    rows = []
    for key, c, cells in _campaigns(d):
        last = c["last10"]
        met = last["goals"] >= 10 and last["share"] >= 0.95 and last["ratio_to_direct"] <= 1.2
        took = c.get("pushes_to_95_over_10")
        rows.append([*cells, "yes" if met else "no",
                     "-" if key in ("prior", "shape-prior", "reference") else
                     (str(took) if took is not None else "not reached")])
    return _table([f"{d['object']} on {d['surface']}, seed {d['seed']}", "goals within 3 cm (true)",
                   "pushes / direct line", "last 10 within 3 cm (95 % CI)", "pushes / direct line (last 10)",
                   ">= 95 % at <= 1.2 over the last 10", "own pushes when 10 goals in a row first reached 95 %"],
                  rows)


def learning_cost(d: dict) -> str:
    """Wall and CPU time per push of push-to with and without learning, on the same seeded goals."""
    s = d["summary"]
    rows = [[label, f"{s[m]['runs']} ({s[m]['pushes']} pushes)", _f(s[m]["wall_per_push_s"]),
             _f(s[m]["cpu_per_push_s"])] for m, label in (("plain", "without --learn"), ("learn", "with --learn"))]
    ls = s["learn"]
    rows.append(["of which recording the push", "", _f(ls["record_wall_per_push_s"], 3),
                 _f(ls["record_cpu_per_push_s"], 3)])
    rows.append(["of which updating the model", "", _f(ls["update_wall_per_push_s"] * 1000, 3) + " ms",
                 _f(ls["update_cpu_per_push_s"] * 1000, 3) + " ms"])
    return _table([f"push-to, the {d['object']} on {d['surface']}, {d['goals']} goals (seed {d['seed']})",
                   "runs", "wall per push [s]", "CPU per push [s]"], rows)


def push_obstacles(d: dict) -> str:
    rows = []
    for key, r in d.items():
        obj, cond, split = key.split("/")
        if split == "all":
            continue
        lo, hi = r["wilson95"]
        rows.append([obj, "avoids them" if cond == "avoid" else "ignores them (baseline)", split,
                     f"{r['runs']} ({_pairs(r['pairs'])})", str(r["refused"]),
                     f"{r['reached_true']} ({r['reached_share'] * 100:.0f} %)", f"{lo * 100:.0f}-{hi * 100:.0f} %",
                     f"{_f(r['mean_pushes_per_free_path_count'])} / {_f(r['mean_pushes_per_free_path_count_reached'])}",
                     str(r["runs_with_object_contact"]), str(r["runs_with_arm_contact"])])
    return _table(["object", "planner", "pairs", "runs (pair seeds)", "refused", "within 3 cm (true)",
                   "95 % interval", "pushes / free-path count (all / reached)", "runs with object-obstacle contact",
                   "runs with arm-obstacle contact"], rows)


def collect_obstacles(d: dict) -> str:
    """A collection among obstacles: its trials, the pushes that ended against a box (vision, ground truth)."""
    o = d["obstacle_outcomes"]
    skipped = ", ".join(f"{k} {v}" for k, v in sorted(d["skipped"].items())) or "-"
    rows = [["object / surface, boxes", f"{d['object']} / {d['surface']}, {d['obstacles']}"],
            ["trials (executed)", f"{d['trials']} ({d['executed']})"],
            ["ended against a box, by vision / by ground truth", f"{o['against_vision']} / {o['against_true']}"],
            ["vision and ground truth agree", f"{o['agree']} of {o['executed']}"],
            ["touched a box during the push (ground truth)", str(o["touched_true"])],
            ["aimed at a box (of them touched one)", f"{o.get('aimed', 0)} ({o.get('aimed_touched_true', 0)})"],
            ["trials with the arm touching a box (ground truth)", str(o["arm_touched_true"])],
            ["redrawn directions", skipped], ["automatic resets", str(d["resets"])]]
    return _table(["figure", "measured"], rows)


def _pairs(seeds: list[int]) -> str:
    s = sorted(seeds)
    return f"{s[0]}-{s[-1]}" if s and s == list(range(s[0], s[-1] + 1)) else ", ".join(map(str, s))


def learn_by_doing_priors(d: dict) -> str:
    """The priors scored offline on the object's reference pushes, and leave-one-object-out over the others."""
    p = d["prior_scores"]
    loo = p.get("loo_rmse_m", {})
    rows = []
    for name, v in p["rmse_m"].items():
        per = loo.get(name)
        rows.append([name, _f(v * 100), ", ".join(f"{o} {x * 100:.1f}" for o, x in per.items()) if per else ""])
    return _table(["prior", f"RMSE on the {p['object']}'s {p['pushes']} reference pushes [cm]",
                   "leave one study object out, RMSE [cm]"], rows)


def tower_ray_two_nodes(d: dict) -> str:
    """The tower evaluation on two Ray nodes: each scene's outcome, and whether it equals the local backend's."""
    same = "yes" if d["identical"] else "no"
    rows = [[seed, "yes" if r["full_tower"] else "no", str(r["stacked"]), _f(r["sim_time_s"], 1), same]
            for seed, r in sorted(d["ray_outcomes"].items(), key=lambda kv: int(kv[0]))]
    return _table(["scene", "full tower (Ray)", "stacked", "simulated [s]", "every field as the local backend"],
                  rows)


def tower_cpu_profile(d: dict) -> str:
    """Shares of a tower build's CPU time per part (benchmarks/tower_cpu_profile.py)."""
    rows = [[k.strip(), f"{100 * v:.0f} %", _f(1000 * d["cpu_per_call_s"][k], 2)] for k, v in d["mean_shares"].items()]
    seeds = ", ".join(str(r["seed"]) for r in d["runs"])
    return (_table(["part", "share of a build's CPU (mean)", "CPU per call [ms]"], rows)
            + f"\n\nScenes {seeds}; CPU / simulated {_f(d['mean_cpu_over_sim'], 3)} (mean, with the timers).")


TABLES: dict[str, tuple[str, Callable[[Any], str]]] = {
    "lasa-summary": ("lasa", lasa_summary),
    "lasa-shapes": ("lasa", lasa_shapes),
    "foundation": ("foundation", foundation),
    "gmr": ("gmr", gmr),
    "tower-summary": ("tower_eval", tower_summary),
    "tower-runs": ("tower_eval", tower_runs),
    "tower-phases": ("tower_eval", tower_phases),
    "tower-ray-two-nodes": ("tower_ray_two_nodes", tower_ray_two_nodes),
    "tower-100-none": ("tower_100_none", tower_kinds),
    "tower-100-none-failed": ("tower_100_none", tower_failed_runs),
    "tower-100-move": ("tower_100_move", tower_kinds),
    "tower-100-move-failed": ("tower_100_move", tower_failed_runs),
    "tower-100-nudge": ("tower_100_nudge", tower_kinds),
    "tower-100-nudge-failed": ("tower_100_nudge", tower_failed_runs),
    "tower-untrained": ("tower_untrained", tower_kinds),
    "tower-untrained-failed": ("tower_untrained", tower_failed_runs),
    "tower-cpu-profile": ("tower_cpu_profile", tower_cpu_profile),
    "push-to-eval": ("push_to_eval_seed2", push_to_eval),
    "push-collection": ("collect30", push_collection),
    "push-floor": ("push_floor", push_floor),
    "push-heldout": ("push_heldout", push_heldout),
    "push-physics": ("push_heldout", push_physics),
    "push-features": ("push_heldout", push_features),
    "push-learning-curve": ("push_learning_curve", push_learning_curve),
    "learn-by-doing-slab": ("learn_by_doing_slab_wood", learn_by_doing),
    "push-obstacles": ("push_obstacles", push_obstacles),
    "collect-obstacles-brick": ("collect_obstacles_brick_wood", collect_obstacles),
    "collect-obstacles-ball": ("collect_obstacles_ball_rubber", collect_obstacles),
    "collect-obstacles-brick-aimed": ("collect_obstacles_brick_wood_aimed", collect_obstacles),
    "collect-obstacles-ball-aimed": ("collect_obstacles_ball_rubber_aimed", collect_obstacles),
    "learn-by-doing-slab-priors": ("learn_by_doing_slab_wood_seed0", learn_by_doing),
    "learn-by-doing-slab-prior-scores": ("learn_by_doing_slab_wood_seed0", learn_by_doing_priors),
    "learn-by-doing-slab-confirm": ("learn_by_doing_slab_wood_seed1", learn_by_doing),
    "learn-by-doing-brick": ("learn_by_doing_brick_wood_seed0", learn_by_doing),
    "learn-by-doing-brick-prior-scores": ("learn_by_doing_brick_wood_seed0", learn_by_doing_priors),
    "learn-by-doing-slab-30": ("learn_by_doing_slab_wood_30_seed0", learn_by_doing_goal),
    "learn-by-doing-can-30": ("learn_by_doing_can_wood_30_seed0", learn_by_doing_goal),
    "learning-cost": ("learning_cost_slab_wood_seed0", learning_cost),
}


def render(name: str) -> str:
    """The Markdown of table ``name``: the table and its source, or a note that it is not generated yet."""
    if name not in TABLES:
        raise KeyError(f"unknown results table '{name}'; available: {', '.join(sorted(TABLES))}")
    source, renderer = TABLES[name]
    command = json.loads((RESULTS / "sources.json").read_text())[source]["command"]
    data = _load(source)
    if data is None:
        return (f'!!! note "Table not generated yet"\n    The results file `docs/results/data/{source}.json` is not '
                f"committed yet. Write it with `{command}`, then copy it with `python docs/results/collect.py`.\n")
    return (f"{renderer(data)}\n\n<small>Generated at build time from `docs/results/data/{source}.json`, "
            f"written by `{command}` and copied by `python docs/results/collect.py`.</small>\n")


def on_page_markdown(markdown: str, page: Any, config: Any, files: Any) -> str:
    return MARKER.sub(lambda m: render(m.group(1)), markdown)
