"""lfd: teach simulated robots in MuJoCo, the way two robot-learning studies taught real ones.

Subpackages (dependencies point one way, top to bottom):

- ``lfd.cli``        the ``lfd`` command line (thin: parses options, calls tasks)
- ``lfd.tasks``      pipelines: image collection, calibration, teaching, DS execution, push collection
- ``lfd.sim``        MuJoCo cells: loading, object placement, stepping, cameras
- ``lfd.robots``     arm descriptions, forward kinematics and IK through mink
- ``lfd.control``    motion primitives executed by the actuators
- ``lfd.perception`` images and point clouds to object identities and positions
- ``lfd.plan``       search (A*) over push graphs
- ``lfd.learn``      pure numpy/scipy algorithms: PCA, GMM, GMR, SEDS, calibration, push regression
- ``lfd.io``         HDF5 schemas and dataset loaders
"""

from lfd._gl import default_mujoco_gl

default_mujoco_gl()  # the one import-time side effect we allow: MUJOCO_GL=egl before MuJoCo loads

__version__ = "0.1.0"

__all__ = ["__version__"]
