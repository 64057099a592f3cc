"""`lfd run-ds` warns when a model's guaranteed contraction cannot arrive within --max-time."""

import numpy as np
import pytest

from lfd.cli.teaching import _warn_if_rate_too_slow
from lfd.robots.katana import base_to_world
from lfd.sim.cell import Cell


class _Model:
    def __init__(self, max_eig):
        self.max_eig = max_eig

    def check_stability(self):
        return self.max_eig


@pytest.fixture(scope="module")
def cell():
    return Cell.load("katana")


def test_slow_guarantee_warns_fast_one_does_not(cell, capsys):
    target = np.array([0.22, 0.0, -0.09])
    tool = base_to_world(cell, (target + [0.0, 0.0, 0.1])[None])[0]  # 10 cm above the target
    _warn_if_rate_too_slow(_Model(-0.02), cell, tool, target, max_time=20.0)  # rate 0.01 /s: ~460 s bound
    assert "only guarantees arriving within" in capsys.readouterr().err
    _warn_if_rate_too_slow(_Model(-1.0), cell, tool, target, max_time=20.0)  # rate 0.5 /s: ~9 s bound
    assert capsys.readouterr().err == ""
