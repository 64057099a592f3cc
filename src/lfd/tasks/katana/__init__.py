"""The Katana's stages: from a scene to a tower.

- :mod:`~lfd.tasks.katana.setup`: the cell, blocks, parking and home posture every stage starts from;
- :mod:`~lfd.tasks.katana.images`: wrist-camera image sets for PCA (docs/katana/recognition.md);
- :mod:`~lfd.tasks.katana.pca_training`: PCA recognition trained and scored on an image set;
- :mod:`~lfd.tasks.katana.recognition`: recognising a block with the wrist camera held above it;
- :mod:`~lfd.tasks.katana.calibration`: overhead-camera calibration points (docs/katana/calibration.md);
- :mod:`~lfd.tasks.katana.teaching_hand`: the simulated teacher's hand that back-drives the arm;
- :mod:`~lfd.tasks.katana.demo_recording`: kinesthetic demonstrations recorded into files
  (docs/katana/teaching.md);
- :mod:`~lfd.tasks.katana.ds`: a learned DS run on the arm (docs/katana/ds-execution.md);
- :mod:`~lfd.tasks.katana.tower`: the tower build (docs/katana/tower.md).
"""

from lfd.io.calibration_points import CalibrationPoints
from lfd.tasks.katana.calibration import collect_calibration_points
from lfd.tasks.katana.demo_recording import (
    TASKS,
    CollectResult,
    Demonstration,
    TeachingSetup,
    collect_demos,
    katana_teaching_setup,
    read_demo_file,
    record_demonstration,
    sample_initial_posture,
    write_demo_file,
)
from lfd.tasks.katana.ds import DSRun, DSRunConfig, DSSession, run_ds, run_ds_session, run_ds_to, simulate_ds
from lfd.tasks.katana.images import CollectionPlan, CollectionResult, collect_images, plan_image_collection
from lfd.tasks.katana.pca_training import RecognitionScores, TrainSettings, evaluate_on_image_set, train_on_image_set
from lfd.tasks.katana.recognition import BlockView, load_recognition, recognize_at
from lfd.tasks.katana.setup import (
    CAPTURE_HEIGHT,
    KATANA_BLOCKS,
    OVERHEAD_CAMERA,
    UNKNOWN_BLOCK,
    WRIST_CAMERA,
    KatanaSetup,
    katana_cell,
    load_katana_cell,
    park_blocks,
    set_home,
    setup_for,
)
from lfd.tasks.katana.teaching_hand import HandGains, HandPath, TeacherHand, Tremor, motors_off
from lfd.tasks.katana.tower import TowerConfig, TowerResult, build_tower

__all__ = [
    "CAPTURE_HEIGHT",
    "KATANA_BLOCKS",
    "OVERHEAD_CAMERA",
    "TASKS",
    "UNKNOWN_BLOCK",
    "WRIST_CAMERA",
    "BlockView",
    "CalibrationPoints",
    "CollectResult",
    "CollectionPlan",
    "CollectionResult",
    "DSRun",
    "DSRunConfig",
    "DSSession",
    "Demonstration",
    "HandGains",
    "HandPath",
    "KatanaSetup",
    "RecognitionScores",
    "TeacherHand",
    "TeachingSetup",
    "TowerConfig",
    "TowerResult",
    "TrainSettings",
    "Tremor",
    "build_tower",
    "collect_calibration_points",
    "collect_demos",
    "collect_images",
    "evaluate_on_image_set",
    "katana_cell",
    "katana_teaching_setup",
    "load_katana_cell",
    "load_recognition",
    "motors_off",
    "park_blocks",
    "plan_image_collection",
    "read_demo_file",
    "recognize_at",
    "record_demonstration",
    "run_ds",
    "run_ds_session",
    "run_ds_to",
    "sample_initial_posture",
    "set_home",
    "setup_for",
    "simulate_ds",
    "train_on_image_set",
    "write_demo_file",
]
