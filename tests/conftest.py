"""Shared fixtures. Rendering defaults to EGL; matplotlib to a non-interactive backend."""

import os

os.environ.setdefault("MPLBACKEND", "Agg")
os.environ.setdefault("MUJOCO_GL", "egl")

import pytest  # noqa: E402

# A tiny 3-joint arm (pan + two pitch links) with a tool site whose +x is the approach axis,
# position servos, a table and one free box. Used by unit tests of the cell, IK and motions.
TINY_ARM_XML = """
<mujoco model="tiny_arm">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="implicitfast"/>
  <worldbody>
    <light pos="0 0 2"/>
    <body name="table" pos="0 0 -0.02"><geom name="table_top" type="box" size="0.6 0.6 0.02"/></body>
    <body name="base" pos="0 0 0.05">
      <geom type="cylinder" size="0.04 0.05" pos="0 0 -0.02" contype="0" conaffinity="0"/>
      <body name="l1" gravcomp="1">
        <joint name="j1" axis="0 0 1" range="-3 3" damping="1"/>
        <geom type="cylinder" size="0.03 0.05" pos="0 0 0.05" mass="0.5"/>
        <body name="l2" pos="0 0 0.1" gravcomp="1">
          <joint name="j2" axis="0 -1 0" range="-0.5 2.5" damping="1"/>
          <geom type="capsule" size="0.02" fromto="0 0 0 0.25 0 0" mass="0.5"/>
          <body name="l3" pos="0.25 0 0" gravcomp="1">
            <joint name="j3" axis="0 -1 0" range="-2.5 2.5" damping="1"/>
            <geom name="l3_geom" type="capsule" size="0.02" fromto="0 0 0 0.2 0 0" mass="0.3"/>
            <site name="tool" pos="0.2 0 0"/>
          </body>
        </body>
      </body>
    </body>
    <body name="box" pos="0.3 0.2 0.02">
      <freejoint/>
      <geom name="box_geom" type="box" size="0.02 0.02 0.02" rgba="1 0 0 1" mass="0.05"/>
    </body>
    <camera name="top" pos="0 0 1.5" xyaxes="1 0 0 0 1 0" fovy="60"/>
  </worldbody>
  <actuator>
    <position name="a1" joint="j1" kp="50" kv="2"/>
    <position name="a2" joint="j2" kp="50" kv="2"/>
    <position name="a3" joint="j3" kp="50" kv="2"/>
  </actuator>
  <keyframe><key name="home" qpos="0 0.5 -1.0  0.3 0.2 0.02 1 0 0 0" ctrl="0 0.5 -1.0"/></keyframe>
</mujoco>
"""


@pytest.fixture
def tiny_arm_xml() -> str:
    return TINY_ARM_XML


def pytest_xdist_auto_num_workers(config: pytest.Config) -> int:
    """``-n auto`` (pyproject's addopts): one test process per CPU this process may use, at most 8;
    ``PYTEST_XDIST_AUTO_NUM_WORKERS`` overrides it (``-n 0`` runs everything in one process)."""
    if os.environ.get("PYTEST_XDIST_AUTO_NUM_WORKERS"):
        return int(os.environ["PYTEST_XDIST_AUTO_NUM_WORKERS"])
    try:
        cpus = len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        cpus = os.cpu_count() or 1
    return max(1, min(cpus, 8))
