"""The ground-truth fence: a decision that reads an object's true pose raises; scoring reads are allowed."""

import numpy as np
import pytest

from lfd.errors import GroundTruthAccessError, LfdError
from lfd.sim.cell import Cell

XML = """
<mujoco>
  <worldbody>
    <geom name="floor" type="plane" size="1 1 0.1"/>
    <body name="fixed" pos="0 0 0.5"><geom type="sphere" size="0.05"/></body>
    <body name="box" pos="0.1 0.2 0.05"><freejoint/><geom type="box" size="0.05 0.05 0.05"/></body>
  </worldbody>
</mujoco>
"""


def test_fence_blocks_object_pose_but_not_scoring_or_fixed_bodies():
    cell = Cell.from_xml_string(XML)
    assert np.allclose(cell.body_pose("box").position, [0.1, 0.2, 0.05])
    with cell.ground_truth_fence():
        assert cell.fenced
        with pytest.raises(GroundTruthAccessError, match="box"):
            cell.body_pose("box")
        assert np.allclose(cell.body_pose("fixed").position, [0, 0, 0.5])  # not an object
        with cell.scoring():
            assert not cell.fenced
            assert np.allclose(cell.body_pose("box").position, [0.1, 0.2, 0.05])
        with pytest.raises(GroundTruthAccessError):
            cell.body_pose("box")
        cell.set_object_pose("box", [0.3, 0.0, 0.05])  # the scene set-up may still place objects
    assert not cell.fenced
    assert np.allclose(cell.body_pose("box").position, [0.3, 0.0, 0.05])
    assert issubclass(GroundTruthAccessError, LfdError)
