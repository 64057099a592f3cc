site_name: lfd
site_description: Teach simulated robots in MuJoCo from demonstration and from experience.
docs_dir: docs
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
exclude_docs: |
  hooks/
  results/collect.py
hooks:
  - docs/hooks/cli_reference.py
  - docs/hooks/results_tables.py
markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
validation:
  nav:
    omitted_files: warn
    not_found: warn
    absolute_links: warn
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn
nav:
  - Home: index.md
  - Katana tower:
      - Recognition (images, PCA): katana/recognition.md
      - Calibration and localisation: katana/calibration.md
      - Kinesthetic teaching: katana/teaching.md
      - Learning a DS (SEDS, LPV-DS): katana/ds-learning.md
      - Executing a DS (run-ds): katana/ds-execution.md
      - The tower: katana/tower.md
  - UR-10 pushing:
      - Push collection: ur10/push-collection.md
      - Push-effect models: ur10/push-models.md
      - Push floor and held-out scoring: ur10/push-floor.md
      - Push physics, learning curves, camera features: ur10/push-physics.md
      - Push planning (push-to): ur10/push-planning.md
      - Obstacles (minigolf): ur10/obstacles.md
      - Learning by doing: ur10/push-learning.md
      - Gymnasium environment: ur10/env.md
  - Learning:
      - LASA benchmark: learning/lasa.md
      - "Past the 2024 state of the art: DAMM gating and CLF-DS": learning/lasa-damm.md
  - Results:
      - Overview: results/index.md
      - Foundation and GMR: results/foundation.md
      - LASA: results/lasa.md
      - Tower: results/tower.md
      - Pushing: results/pushing.md
  - Reference:
      - Command line: reference/cli.md
      - File formats: reference/file-formats.md
      - Frames and units: reference/frames-and-units.md
      - Robots and cells: reference/robots.md
      - Evaluation protocol: reference/protocol.md
      - Parallel backends: reference/parallel.md
      - Errors and bad input: reference/errors.md
  - Architecture: architecture.md
  - Design decisions: decisions.md
