"""HDF5 files of learned models (kept for importers of ``lfd.io.models``): see :mod:`lfd.model_files`.

The helpers live below :mod:`lfd.learn` so that the learners can save and load without importing
:mod:`lfd.io` (which builds on :mod:`lfd.learn`).
"""

from lfd.model_files import read_model_h5, write_model_h5

__all__ = ["read_model_h5", "write_model_h5"]
