"""Demonstration loaders (LASA .mat, lfd.demos/1 HDF5, CSV) and their error messages."""


import h5py
import numpy as np
import pytest
import scipy.io

from lasa_data import LASA  # $LFD_LASA or ../shared/lasa; CI fails if missing
from lfd.errors import DataFileError
from lfd.io.demos import load_demos, make_demo, stack_demos, write_demos


def _csv(path, rows, header="t,x,y"):
    text = (header + "\n" if header else "") + "\n".join(",".join(map(str, r)) for r in rows)
    path.write_text(text)
    return path


def test_csv_with_and_without_header(tmp_path):
    rows = [(0.1 * i, i, 2 * i, 3 - i) for i in range(10)]
    d1 = load_demos(_csv(tmp_path / "a.csv", rows, "t,x,y,z"))[0]
    d2 = load_demos(_csv(tmp_path / "b.csv", rows, None))[0]
    np.testing.assert_array_equal(d1.pos, d2.pos)
    assert d1.dim == 3
    np.testing.assert_allclose(d1.vel[:, 0], 10.0)
    np.testing.assert_array_equal(d1.target, [9, 18, -6])
    assert len(load_demos(tmp_path)) == 2


@pytest.mark.parametrize(("rows", "header", "match"), [
    ([(0, 1, 2), (1, 1, 2), (2, np.nan, 2)], "t,x,y", "NaN"),
    ([(0, 1, 2), (1, 1, 2)], "t,x,y", "too short"),
    ([(0, 1, 2), (1, 1, 2), (2, 1, 2)], "time,a,b", "wrong columns"),
    ([(0, 1), (1, 1), (2, 1)], None, "wrong columns"),
    ([(0, 1, 2), (0, 1, 2), (2, 1, 2)], None, "increasing"),
])
def test_bad_csv(tmp_path, rows, header, match):
    with pytest.raises(DataFileError, match=match):
        load_demos(_csv(tmp_path / "bad.csv", rows, header))


def test_missing_unsupported_and_empty(tmp_path):
    with pytest.raises(DataFileError, match="not found"):
        load_demos(tmp_path / "none.csv")
    (tmp_path / "x.txt").write_text("1")
    with pytest.raises(DataFileError, match="unsupported"):
        load_demos(tmp_path / "x.txt")
    with pytest.raises(DataFileError, match="no demonstration files"):
        load_demos(tmp_path)
    (tmp_path / "c.mat").write_bytes(b"not a mat file at all")
    with pytest.raises(DataFileError, match="c.mat"):
        load_demos(tmp_path / "c.mat")


def test_h5_round_trip_and_schema(tmp_path):
    t = np.linspace(0, 1, 20)
    pos = np.column_stack([t, t**2, 1 - t])
    d = make_demo(t, pos, target=[1.0, 1.0, 0.0], joints=np.zeros((20, 6)), quat=np.tile([1.0, 0, 0, 0], (20, 1)))
    path = write_demos(tmp_path / "d.h5", [d, d], task="pick", frame="katana_base")
    with h5py.File(path) as f:
        assert f.attrs["lfd_schema"] == "lfd.demos/1" and f.attrs["units"] == "m"
        assert f.attrs["task"] == "pick" and list(f) == ["demo_000", "demo_001"]
        np.testing.assert_array_equal(f["demo_001"].attrs["target"], [1, 1, 0])
        del f  # no vel in a hand-written file: differentiated on load
    with h5py.File(path, "a") as f:
        del f["demo_000/vel"]
    back = load_demos(path)
    np.testing.assert_allclose(back[0].vel, np.gradient(pos, t, axis=0))
    np.testing.assert_array_equal(back[1].joints, d.joints)
    X, Xd, att = stack_demos(back)
    np.testing.assert_allclose(X[-1], pos[-1] - [1, 1, 0])
    np.testing.assert_array_equal(att, [1, 1, 0])
    with h5py.File(tmp_path / "other.h5", "w") as f:
        f.attrs["lfd_schema"] = "something/9"
    with pytest.raises(DataFileError, match="lfd_schema"):
        load_demos(tmp_path / "other.h5")


def test_tiny_lasa_like_mat(tmp_path):
    dt = np.dtype([("pos", "O"), ("t", "O"), ("vel", "O"), ("acc", "O"), ("dt", "O")])
    demos = np.empty((1, 2), dtype=object)
    for i in range(2):
        rec = np.empty((1, 1), dtype=dt)
        t = np.linspace(0, 1, 10)[None]
        pos = np.vstack([np.linspace(-5 - i, 0, 10), np.linspace(3, 0, 10)])
        rec[0, 0] = (pos, t, np.gradient(pos, t[0], axis=1), pos * 0, np.array([[0.1]]))
        demos[0, i] = rec
    scipy.io.savemat(tmp_path / "Tiny.mat", {"dt": 0.1, "demos": demos})
    out = load_demos(tmp_path / "Tiny.mat")
    assert len(out) == 2 and out[1].pos.shape == (10, 2)
    np.testing.assert_allclose(out[1].pos[0], [-6, 3])
    np.testing.assert_allclose(out[0].target, [0, 0])


@pytest.mark.skipif(not (LASA / "Angle.mat").exists(), reason="LASA data not available")
def test_real_lasa_file():
    demos = load_demos(LASA / "Angle.mat")
    assert len(demos) == 7 and demos[0].pos.shape == (1000, 2)
    np.testing.assert_allclose(demos[0].target, 0.0, atol=1e-9)


def test_trim_rest_drops_resting_start_and_end_keeps_final_sample():
    t = np.arange(100) * 0.01
    s = np.clip((t - 0.2) / 0.6, 0.0, 1.0)  # at rest 0-0.2 s and 0.8-1.0 s
    pos = np.stack([0.1 * (1 - (3 * s**2 - 2 * s**3)), 0.05 * (1 - s)], axis=1)
    d = make_demo(t, pos, target=[0.0, 0.0], joints=np.zeros((100, 2)))
    speed = np.linalg.norm(d.vel, axis=1)
    tr = d.trim_rest(0.05)
    moving = np.flatnonzero(speed > 0.05 * speed.max())
    np.testing.assert_array_equal(tr.t, np.append(t[moving[0]:moving[-1] + 1], t[-1]))
    np.testing.assert_array_equal(tr.pos[-1], pos[-1])
    assert tr.joints is not None and tr.joints.shape == (len(tr.t), 2)
    assert tr.t[0] > 0.15 and np.linalg.norm(tr.vel[0]) > 0.05 * speed.max()
    assert d.trim_rest(0.0) is d
    X, Xd, att = stack_demos([d], trim_rest=0.05)
    np.testing.assert_array_equal(X, tr.rel)
    np.testing.assert_array_equal(Xd, tr.vel)
    X1, _, _ = stack_demos([d])  # default: every sample, as before
    assert len(X1) == 100
    X2, _, _ = stack_demos([d], step=2, trim_rest=0.05)
    np.testing.assert_array_equal(X2, tr.rel[::2])
    with pytest.raises(ValueError, match="trim_rest"):
        stack_demos([d], trim_rest=1.0)
    with pytest.raises(ValueError, match="fraction"):
        d.trim_rest(-0.1)
