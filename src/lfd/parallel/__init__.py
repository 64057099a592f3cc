"""Where parallel work runs: ``--backend local`` (processes on this machine) or ``ray`` (Ray actors,
on this machine or a cluster), behind one interface (:class:`WorkerPool` over a backend's :class:`Workers`).

Workers keep their expensive state (a MuJoCo cell) alive between tasks; results come back to the
driver as they finish, and the driver alone writes the output file. A lost worker's task is rerun
from where it stopped. Ray is optional: ``pip install -e ".[cluster]"``.
"""

from __future__ import annotations

from lfd.parallel.backend import (
    BACKENDS,
    RAY_INSTALL_HINT,
    BackendError,
    BackendOptions,
    TaskRun,
    WorkerPool,
    Workers,
    WorkerSpec,
    make_workers,
    require_ray,
    run_tasks,
)

__all__ = [
    "BACKENDS",
    "RAY_INSTALL_HINT",
    "BackendError",
    "BackendOptions",
    "TaskRun",
    "WorkerPool",
    "WorkerSpec",
    "Workers",
    "make_workers",
    "require_ray",
    "run_tasks",
]
