"""Metrics that can fail: eval-seds judges a deliberately bad model as bad on data in metres, and the push
outcome labels (success, slipped, toppled, stuck) follow their definitions."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from lfd.cli import app

runner = CliRunner()


def _metre_demos(tmp_path: Path) -> Path:
    """Three 2-D reaching demos in metres (start 0.1-0.12 m from the target at the origin), 4 s each."""
    from lfd.io.demos import make_demo, write_demos

    t = np.linspace(0.0, 4.0, 200)
    demos = []
    for k, ang in enumerate((0.3, 0.8, 1.3)):
        r = (0.10 + 0.01 * k) * np.exp(-1.5 * t)
        demos.append(make_demo(t, np.stack([r * np.cos(ang), r * np.sin(ang)], axis=1)))
    return write_demos(tmp_path / "metre.h5", demos, task="reach", frame="test")


def _linear_seds(a: float, path: Path) -> Path:
    """A one-Gaussian SEDS whose regression is xdot = -a x (2-D): a = 1.5 fits the demos, a = 0.005 crawls."""
    from lfd.learn.seds import SEDSModel

    sxx = np.eye(2) * 1e-3
    A = -a * np.eye(2)
    cov = np.block([[sxx, sxx @ A.T], [A @ sxx, A @ sxx @ A.T + 1e-9 * np.eye(2)]])
    return SEDSModel([1.0], [np.zeros(4)], [cov], np.zeros(2)).save(path)


def _eval(model: Path, demos: Path, *extra: str) -> dict:
    res = runner.invoke(app, ["eval-seds", str(model), "--demos", str(demos), "--json", "--n-random", "20", *extra])
    assert res.exit_code == 0, res.output
    return json.loads(res.output)


def test_eval_seds_fails_a_crawling_model_on_metre_data(tmp_path):
    demos = _metre_demos(tmp_path)
    good = _eval(_linear_seds(1.5, tmp_path / "good.h5"), demos)
    bad = _eval(_linear_seds(0.005, tmp_path / "bad.h5"), demos)
    assert good["scale"] == pytest.approx(0.12, rel=0.01)  # start distance to the last sample
    assert good["converged_fraction"] == 1.0 and good["rmse"] < 1e-3  # finite-difference velocities of the demos
    # exp(-0.005 x 200 s) = 0.37: never within 2 % of 12 cm (the old fixed tolerance of 1.0 m passed it at step 0)
    assert bad["converged_fraction"] == 0.0
    assert bad["rmse"] > 20 * good["rmse"]
    # the tolerance is settable: 50 % of the scale is reached by the crawl too
    assert _eval(tmp_path / "bad.h5", demos, "--arrive-tol", "0.5")["converged_fraction"] > 0.0


def test_eval_seds_tolerances_do_not_depend_on_units(tmp_path):
    """The same demos in millimetres and the same model rescaled give the same verdicts."""
    from lfd.io.demos import load_demos, make_demo, write_demos

    demos_m = load_demos(_metre_demos(tmp_path))
    mm = write_demos(tmp_path / "mm.h5", [make_demo(d.t, d.pos * 1000.0) for d in demos_m], task="reach",
                     frame="test")
    m = _eval(_linear_seds(0.005, tmp_path / "bad.h5"), tmp_path / "metre.h5")
    mmres = _eval(tmp_path / "bad.h5", mm)  # a linear DS is scale-free: same model in mm
    assert mmres["converged_fraction"] == m["converged_fraction"] == 0.0
    assert mmres["scale"] == pytest.approx(1000.0 * m["scale"])


# ---------------------------------------------------------------------------------------------- push outcomes
def _detection(xy: tuple[float, float], top: float, found: bool = True):
    from lfd.perception.pointcloud import Detection, PointCloud

    pts = np.array([[xy[0], xy[1], z] for z in np.linspace(0.0, top, 50)], dtype=np.float32)
    return Detection(found, np.array([xy[0], xy[1], top / 2]) if found else np.full(3, np.nan), len(pts),
                     PointCloud(pts, np.zeros_like(pts, dtype=np.uint8)))


@pytest.mark.parametrize(("end", "top", "rolls", "collided", "expected"), [
    ((0.08, 0.00), 0.05, False, False, "success"),    # 8 cm straight ahead, upright
    ((0.05, 0.04), 0.05, False, False, "slipped"),    # 4 cm sideways for 5 cm ahead: 39 deg off the push
    ((0.06, 0.00), 0.02, False, False, "toppled"),    # top 2 cm instead of 5 cm
    ((0.06, 0.00), 0.02, True, False, "success"),     # a rolling object has no upright: never toppled
    ((0.005, 0.00), 0.05, False, False, "stuck"),     # moved 5 mm
    ((0.08, 0.00), 0.05, False, True, "stuck"),       # the arm collided
    ((0.02, 0.00), 0.05, False, False, "none"),       # 2 cm ahead: too short for a success, not stuck
])
def test_push_outcome_labels(end, top, rolls, collided, expected):
    from lfd.tasks.ur10.cycle import label_outcome

    start = np.array([0.0, 0.0, 0.025])
    oc = label_outcome(start, _detection(end, top), 0.0, upright_height=0.05, rolls=rolls, collided=collided)
    flags = {"success": oc.success, "slipped": oc.slipped, "toppled": oc.toppled, "stuck": oc.stuck}
    assert [k for k, v in flags.items() if v] == ([] if expected == "none" else [expected])
    assert oc.along_m == pytest.approx(end[0]) and oc.lateral_m == pytest.approx(abs(end[1]))


def test_push_outcome_of_an_unseen_object_has_no_label():
    from lfd.tasks.ur10.cycle import label_outcome

    oc = label_outcome(np.zeros(3), _detection((0, 0), 0.05, found=False), 0.0, upright_height=0.05, rolls=False,
                       collided=False)
    assert not (oc.success or oc.slipped or oc.toppled or oc.stuck) and np.isnan(oc.travelled_m)
