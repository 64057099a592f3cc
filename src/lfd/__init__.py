"""lfd: teach simulated robots in MuJoCo, the way two robot-learning studies taught real ones.

Subpackages, top first: each imports only those below it (``tests/test_layers.py`` checks the source):

- ``lfd.cli``        the ``lfd`` command line (thin: validates options, calls one task, prints a summary)
- ``lfd.envs``       Gymnasium environments over the cells and tasks
- ``lfd.tasks``      pipelines: image collection, calibration, teaching, DS execution, push collection, the tower
- ``lfd.viz``        figures and videos
- ``lfd.io``         file schemas and dataset readers/writers (HDF5 push datasets, image sets, demos, models)
- ``lfd.perception`` images and point clouds to object identities and positions
- ``lfd.control``    motion primitives executed by the actuators
- ``lfd.robots``     arm descriptions, forward kinematics and IK through mink
- ``lfd.sim``        MuJoCo cells: loading, object placement, stepping, cameras; the Katana's base frame and
  closed-form kinematics the tabletop layout needs
- ``lfd.parallel``   worker pools (local processes or Ray) that keep per-worker state
- ``lfd.plan``       search (A*) over push graphs, tower stacking order
- ``lfd.learn``      pure numpy/scipy/sklearn algorithms: PCA, GMM, GMR, SEDS, LPV-DS, calibration, push regression

Below them, top-level modules every layer may use: ``lfd.errors``, ``lfd.validation``, ``lfd.paths``,
``lfd.atomic`` (atomic file replacement), ``lfd.model_files`` (HDF5 model files).
"""

from lfd._gl import default_mujoco_gl

default_mujoco_gl()  # the one import-time side effect we allow: MUJOCO_GL=egl before MuJoCo loads

__version__ = "0.1.0"

__all__ = ["__version__"]
