"""Running a learned DS (SEDS or LPV-DS) on the Katana through IK.

- :mod:`~lfd.tasks.katana.ds.constraints`: where the reference may go (floor, keep-out half-spaces,
  the outer reach limit, their projection);
- :mod:`~lfd.tasks.katana.ds.loop`: the control loop :func:`run_ds`, the DS alone (:func:`simulate_ds`),
  the reach check;
- :mod:`~lfd.tasks.katana.ds.session`: one motion to a world target (:func:`run_ds_to`) and the whole
  ``lfd run-ds`` job (:class:`DSRunConfig`, :func:`run_ds_session`).
"""

from lfd.tasks.katana.ds.constraints import (
    HalfSpace,
    KeepOut,
    ReachLimit,
    ReferenceProjection,
    katana_keep_out,
    katana_reach_table,
    project_halfspaces,
    separating_halfspace,
    table_floor,
    to_base_z,
)
from lfd.tasks.katana.ds.loop import (
    DSRun,
    current_yaw,
    ds_velocity,
    reach_check,
    run_ds,
    simulate_ds,
    tracking_deviation,
)
from lfd.tasks.katana.ds.session import (
    DSRunConfig,
    DSSession,
    rate_warning,
    run_ds_session,
    run_ds_to,
    write_run_file,
)

__all__ = [
    "DSRun",
    "DSRunConfig",
    "DSSession",
    "HalfSpace",
    "KeepOut",
    "ReachLimit",
    "ReferenceProjection",
    "current_yaw",
    "ds_velocity",
    "katana_keep_out",
    "katana_reach_table",
    "project_halfspaces",
    "rate_warning",
    "reach_check",
    "run_ds",
    "run_ds_session",
    "run_ds_to",
    "separating_halfspace",
    "simulate_ds",
    "table_floor",
    "to_base_z",
    "tracking_deviation",
    "write_run_file",
]
