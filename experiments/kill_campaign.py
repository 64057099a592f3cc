"""Crash safety under repeated kills: SIGKILL four writing commands at random moments and check their files.

For each command (small runs, so that the whole campaign takes minutes):

* ``collect pushes`` (3 trials, episodes of 3), ``collect images`` (2 blocks, 160 x 120, 13 images),
  ``collect demos`` (3 pick demonstrations), ``train-seds`` (K = 2, 3 trials, on the demos of an
  uninterrupted ``collect demos``);

the campaign first runs it once uninterrupted (the **reference**), then, ``--kills`` times: starts it,
waits a random (seeded) time drawn uniformly from [0.8 x its start-up time (imports, cell loading: a run
with nothing left to do), the reference's wall time], and SIGKILLs it.
After every kill it opens the output with lfd's own readers and records whether it is readable and how many
finished units (trials, images, demonstrations; the model for ``train-seds``) it holds, against the
number there just before the kill. The next start resumes (``train-seds`` starts over). When a start
finishes before its kill, the result is compared with the reference and the outputs are removed (a new
round begins). At the end every command is run to completion once more and compared with the reference.

Reported per command (``results.json`` and ``results.md`` in ``--out``):

* ``unreadable``: kills after which the output could not be read (goal 0);
* ``finished_units_lost_max``: the most finished units that disappeared across one kill (goal 0; the unit
  in progress is the only work a kill may cost, and it is redone on the rerun);
* ``duplicates``: repeated units in any final file (goal 0);
* ``final_equal``: every completed file equals the reference's in content (datasets and attributes; wall
  times, creation dates and lfd's timing figures left out) - for ``collect pushes`` the comparison is of the
  recorded trials' values.

Run: ``python experiments/kill_campaign.py [--kills 20] [--seed 0] [--commands pushes,images,demos,seds]``.
The wall times depend on the machine's load (they only set the kill moments).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import h5py
import numpy as np

#: attributes / datasets that legitimately differ between two runs (clocks, versions, dates)
_VOLATILE = ("wall", "cpu", "created", "time_s", "lfd_version", "duration_wall", "elapsed")


def _volatile(key: str) -> bool:
    return any(v in key for v in _VOLATILE)


# ---------------------------------------------------------------------------------------------- commands
@dataclass
class Command:
    """One command of the campaign: its argv (``{w}`` = work folder), how to count its finished units,
    how to read its content for the comparison, and which paths are its outputs."""

    name: str
    argv: list[str]
    count: Callable[[Path], int]
    content: Callable[[Path], dict[str, Any]]
    outputs: list[str]
    resumes: bool = True
    setup: Callable[[Path, Path], None] | None = None


def _h5_content(path: Path) -> dict[str, Any]:
    """Every dataset and attribute of an HDF5 file (links resolved), volatile keys left out."""
    out: dict[str, Any] = {}
    with h5py.File(path, "r") as f:
        out.update({f"@{k}": _plain(v) for k, v in f.attrs.items() if not _volatile(k)})

        def visit(name: str, obj: Any) -> None:
            if _volatile(name):
                return
            for k, v in obj.attrs.items():
                if not _volatile(k):
                    out[f"{name}@{k}"] = _plain(v)
            if isinstance(obj, h5py.Dataset):
                out[name] = _plain(obj[()])

        f.visititems(visit)
        for name in f:  # external links are not followed by visititems
            obj = f[name]
            if isinstance(f.get(name, getlink=True), h5py.ExternalLink) and isinstance(obj, h5py.Group):
                for k, v in obj.attrs.items():
                    if not _volatile(k):
                        out[f"{name}@{k}"] = _plain(v)
                obj.visititems(lambda n, o, name=name: visit(f"{name}/{n}", o) if isinstance(o, h5py.Dataset)
                               else None)
    return out


def _plain(v: Any) -> Any:
    if isinstance(v, bytes):
        return v.decode(errors="replace")
    if isinstance(v, np.ndarray) and v.dtype.kind == "O":
        return [bytes(x).hex() if isinstance(x, bytes | np.ndarray) else str(x) for x in v]
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, np.generic):
        return v.item()
    return v


def _pushes_count(w: Path) -> int:
    from lfd.io.push_dataset import PushDataset

    path = w / "pushes.h5"
    if not path.exists():
        return 0
    ds = PushDataset.open(path)
    idx = ds.indices()
    for i in idx:
        ds.read_trial(i)  # every finished trial must be readable
    return len(idx)


def _pushes_content(w: Path) -> dict[str, Any]:
    from lfd.io.push_dataset import PushDataset

    ds = PushDataset.open(w / "pushes.h5")
    out: dict[str, Any] = {}
    for i in ds.indices():
        t = ds.read_trial(i)
        for k, v in t.items():
            if k == "attrs":
                out.update({f"{i}@{a}": _plain(x) for a, x in v.items() if not _volatile(a)})
            elif not _volatile(k):
                out[f"{i}/{k}"] = [bytes(b).hex() for b in v] if isinstance(v, list) else _plain(v)
    out["@indices"] = ds.indices()
    return out


def _images_count(w: Path) -> int:
    from lfd.io.image_sets import load_image_set, parts_dir

    path = w / "images.h5"
    parts = parts_dir(path)
    if parts.is_dir():
        n = 0
        while (parts / f"img_{n:05d}.h5").is_file():
            with h5py.File(parts / f"img_{n:05d}.h5", "r") as f:
                f["image"][()]
            n += 1
        return n
    return len(load_image_set(path)) if path.exists() else 0


def _demos_count(w: Path) -> int:
    from lfd.tasks.katana.demo_recording import read_demo_file

    path = w / "pick.h5"
    return len(read_demo_file(path)[0]) if path.exists() else 0


def _seds_count(w: Path) -> int:
    from lfd.io.metrics import read_metrics
    from lfd.learn.dynamical_system import load_ds

    path = w / "model.h5"
    if (w / "metrics.json").exists():
        read_metrics(w / "metrics.json")
    if not path.exists():
        return 0
    load_ds(path)
    return 1


def _seds_setup(w: Path, shared: Path) -> None:
    shutil.copy(shared / "pick.h5", w / "pick.h5")


def commands(python: str) -> dict[str, Command]:
    lfd = [python, "-c", "from lfd.cli import main; main()"]
    return {
        "pushes": Command("collect pushes", [*lfd, "collect", "pushes", "--object", "ball", "--surface", "wood",
                                             "--n", "3", "--episode-len", "3", "--image-hz", "1", "--seed", "1",
                                             "--out", "{w}/pushes.h5"],
                          _pushes_count, _pushes_content, ["pushes.h5", "pushes.h5.parts", "metrics.json"]),
        "images": Command("collect images", [*lfd, "collect", "images", "--out", "{w}/images.h5", "--objects",
                                             "block_cube,block_brick", "--images-per-object", "2",
                                             "--test-per-object", "1", "--unknown-images", "1",
                                             "--empty-images", "1", "--table-images-per-object", "2",
                                             "--width", "160", "--height", "120", "--seed", "1"],
                          _images_count, lambda w: _h5_content(w / "images.h5"),
                          ["images.h5", "images.h5.parts", "metrics.json"]),
        "demos": Command("collect demos", [*lfd, "collect", "demos", "--task", "pick", "--n", "3", "--seed", "1",
                                           "--no-plot", "--out", "{w}/pick.h5"],
                         _demos_count, lambda w: _h5_content(w / "pick.h5"), ["pick.h5", "pick_metrics.json"]),
        "seds": Command("train-seds", [*lfd, "train-seds", "--demos", "{w}/pick.h5", "--K", "2", "--trials", "3",
                                       "--max-iter", "150", "--step", "2", "--out", "{w}/model.h5"],
                        _seds_count, lambda w: _h5_content(w / "model.h5"), ["model.h5", "model.png", "metrics.json"],
                        resumes=False, setup=_seds_setup),
    }


# ---------------------------------------------------------------------------------------------- campaign
@dataclass
class Report:
    command: str
    kills: int = 0
    unreadable: int = 0
    finished_units_lost_max: int = 0
    completed_rounds: int = 0
    rounds_equal: int = 0
    duplicates: int = 0
    final_equal: bool = False
    units: int = 0
    reference_wall_s: float = 0.0
    startup_s: float = 0.0
    campaign_wall_s: float = 0.0
    errors: list[str] = field(default_factory=list)


def _run(argv: list[str], env: dict[str, str], timeout: float = 900) -> tuple[int, float, str]:
    t0 = time.perf_counter()
    p = subprocess.run(argv, check=False, env=env, capture_output=True, text=True, timeout=timeout)
    return p.returncode, time.perf_counter() - t0, (p.stdout + p.stderr)[-2000:]


def _safe_count(cmd: Command, w: Path) -> tuple[int | None, str]:
    try:
        return cmd.count(w), ""
    except Exception as exc:  # an unreadable file is what the campaign looks for
        return None, f"{type(exc).__name__}: {exc}"


def _equal(a: dict[str, Any], b: dict[str, Any]) -> bool:
    return json.dumps(a, sort_keys=True, default=str) == json.dumps(b, sort_keys=True, default=str)


def _duplicates(cmd: Command, w: Path) -> int:
    if cmd.name == "collect pushes":
        from lfd.io.push_dataset import PushDataset

        idx = PushDataset.open(w / "pushes.h5").indices()
        return len(idx) - len(set(idx)) + (0 if idx == list(range(len(idx))) else 1)
    return 0


def campaign(key: str, cmd: Command, *, kills: int, rng: np.random.Generator, root: Path, shared: Path,
             env: dict[str, str], log: Callable[[str], None]) -> Report:
    rep = Report(cmd.name)
    ref_dir = root / f"{key}_reference"
    ref_dir.mkdir(parents=True)
    if cmd.setup:
        cmd.setup(ref_dir, shared)
    rc, wall, out = _run([a.format(w=ref_dir) for a in cmd.argv], env)
    if rc != 0:
        raise RuntimeError(f"{cmd.name} reference run failed ({rc}): {out}")
    rep.reference_wall_s = wall
    reference = cmd.content(ref_dir)
    rep.units = cmd.count(ref_dir)
    # the start-up (imports, loading the cell) before any unit is written: kills are drawn after most of it
    if cmd.resumes:
        _, startup, _ = _run([a.format(w=ref_dir) for a in cmd.argv], env)  # nothing left to do: start-up only
    else:
        _, startup, _ = _run([sys.executable, "-c", "import lfd.cli.seds, lfd.learn.seds, lfd.viz.learn_plots"], env)
    rep.startup_s = startup
    log(f"{cmd.name}: reference {wall:.1f} s, {rep.units} units, start-up {startup:.1f} s")
    w = root / key
    t_all = time.perf_counter()

    def fresh() -> None:
        if w.exists():
            shutil.rmtree(w)
        w.mkdir(parents=True)
        if cmd.setup:
            cmd.setup(w, shared)

    fresh()
    argv = [a.format(w=w) for a in cmd.argv]
    while rep.kills < kills:
        delay = float(rng.uniform(0.8 * rep.startup_s, max(rep.reference_wall_s, rep.startup_s + 0.5)))
        proc = subprocess.Popen(argv, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        t0 = time.perf_counter()
        before = 0
        while time.perf_counter() - t0 < delay and proc.poll() is None:
            time.sleep(0.05)
        if proc.poll() is None:
            n, _ = _safe_count(cmd, w)  # just before the kill (a unit may still finish in between)
            before = n or 0
            os.kill(proc.pid, signal.SIGKILL)
            proc.wait()
            rep.kills += 1
            after, err = _safe_count(cmd, w)
            if after is None:
                rep.unreadable += 1
                rep.errors.append(f"kill {rep.kills}: {err}")
                log(f"  kill {rep.kills} at {delay:.1f} s: UNREADABLE {err}")
                fresh()  # a broken output would stop the campaign: start over, counted above
                continue
            lost = max(0, before - after) if cmd.resumes else 0
            rep.finished_units_lost_max = max(rep.finished_units_lost_max, lost)
            log(f"  kill {rep.kills} at {delay:.1f} s: {after} units readable (before {before}, lost {lost})")
        else:
            ok = proc.returncode == 0 and _equal(cmd.content(w), reference)
            rep.completed_rounds += 1
            rep.rounds_equal += bool(ok)
            rep.duplicates += _duplicates(cmd, w)
            log(f"  round {rep.completed_rounds} completed (exit {proc.returncode}), equal to reference: {ok}")
            if cmd.resumes:
                fresh()  # a new round; train-seds keeps its model, so later kills land on a finished one
    rc, _, out = _run(argv, env)  # the rerun to completion after the last kill
    n, err = _safe_count(cmd, w)
    rep.final_equal = rc == 0 and n == rep.units and _equal(cmd.content(w), reference) and \
        rep.rounds_equal == rep.completed_rounds
    rep.duplicates += _duplicates(cmd, w) if rc == 0 else 0
    if rc != 0:
        rep.errors.append(f"final run exit {rc}: {out[-300:]}")
    rep.campaign_wall_s = time.perf_counter() - t_all
    log(f"{cmd.name}: final run exit {rc}, {n} units, equal to reference: {rep.final_equal}")
    return rep


def table(reports: list[Report], kills: int = 0) -> str:
    rows = ["| command | kills | unreadable after a kill (goal 0) | finished units lost per kill, max (goal 0) "
            "| duplicates (goal 0) | final files = uninterrupted run | rounds completed between kills (equal) "
            "| units per run | reference wall [s] |",
            "|---|---|---|---|---|---|---|---|---|"]
    for r in reports:
        rows.append(f"| `{r.command}` | {r.kills} | {r.unreadable} | {r.finished_units_lost_max} | {r.duplicates} | "
                    f"{'yes' if r.final_equal else 'NO'} | {r.completed_rounds} ({r.rounds_equal}) | {r.units} | "
                    f"{r.reference_wall_s:.1f} |")
    return "\n".join(rows) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--kills", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--commands", default="pushes,images,demos,seds")
    ap.add_argument("--out", type=Path, default=Path("data/experiments/kill_campaign"))
    args = ap.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    cmds = commands(sys.executable)
    keys = [k.strip() for k in args.commands.split(",") if k.strip()]
    env = {**os.environ, "OMP_NUM_THREADS": "1", "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    reports: list[Report] = []
    t0, cpu0 = time.perf_counter(), time.process_time()
    with tempfile.TemporaryDirectory(prefix="lfd_kill_") as tmp:
        root = Path(tmp)
        shared = root / "shared"
        shared.mkdir()
        if "seds" in keys:  # train-seds trains on the demos of an uninterrupted collect demos
            rc, _, out = _run([a.format(w=shared) for a in cmds["demos"].argv], env)
            if rc != 0:
                raise RuntimeError(out)
        for key in keys:
            reports.append(campaign(key, cmds[key], kills=args.kills, rng=rng, root=root, shared=shared, env=env,
                                    log=lambda s: print(s, flush=True)))
    args.out.mkdir(parents=True, exist_ok=True)
    command = (f"python experiments/kill_campaign.py --kills {args.kills} --seed {args.seed} "
               f"--commands {args.commands}")
    runs = [{"command": command, "wall_s": time.perf_counter() - t0, "driver_cpu_s": time.process_time() - cpu0,
             "commands": keys}]
    results = [{**r.__dict__, "run": command} for r in reports]
    old_file = args.out / "results.json"
    if old_file.exists():  # a run of some commands replaces their rows and keeps the others'
        old = json.loads(old_file.read_text())
        names = {r["command"] for r in results}
        results = [r for r in old.get("results", []) if r["command"] not in names] + results
        runs = [r for r in old.get("runs", []) if set(r.get("commands", [])) - set(keys)] + runs
    order = [c.name for c in cmds.values()]
    results.sort(key=lambda r: order.index(r["command"]) if r["command"] in order else len(order))
    res = {"note": "wall times under the machine's load at the time; they only set the kill moments",
           "runs": runs, "results": results}
    old_file.write_text(json.dumps(res, indent=2) + "\n")
    md = table([Report(**{k: v for k, v in r.items() if k != "run"}) for r in results], args.kills)
    (args.out / "results.md").write_text("Kill campaign (" + "; ".join(f"`{r['command']}`" for r in runs)
                                         + "):\n\n" + md)
    print(md)
    bad = [r for r in reports if r.unreadable or r.finished_units_lost_max or r.duplicates or not r.final_equal]
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main())
