site_name: gesturefsm
site_description: Drive a robot arm with hand gestures
docs_dir: docs
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
markdown_extensions:
  - tables
  - admonition
  - toc:
      permalink: true
# Every page is listed here; a page missing from the nav, a broken link or a missing page
# fails `mkdocs build --strict` (the suite runs it: tests/test_docs_site.py).
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Tutorials:
      - Drive the arm with your webcam: tutorials/webcam.md
      - Your own behaviour and scenario: tutorials/your-own.md
      - Record, train and use your own gestures: tutorials/gestures.md
      - Drive your own arm: tutorials/your-arm.md
      - Connect a real arm over ROS 2: tutorials/ros2.md
      - Run a user study: tutorials/study.md
  - Concepts:
      - The pipeline: concepts/pipeline.md
      - Modes and the state machine: concepts/modes.md
      - Uncertainty and unknown: concepts/uncertainty.md
      - Safety: concepts/safety.md
      - The arm and the task world: concepts/robots.md
      - Writing a plugin: concepts/plugins.md
  - Guides:
      - The dashboard: dashboard.md
      - Runs in 3-D with Rerun: rerun.md
      - LeRobot datasets: lerobot.md
      - The camera: camera.md
      - Dynamic gestures: dynamic.md
      - A real arm over ROS 2: ros2.md
      - Safety with a real arm: safety.md
  - Reference:
      - Command line: reference/cli.md
      - Gesture files: reference/gestures.md
      - Behaviour files: reference/behaviours.md
      - Scene files: reference/scenes.md
      - Scenario files: reference/scenario-files.md
      - Scenario steps and criteria: reference/scenarios.md
      - Arm files: reference/arm-file.md
      - Robot files: reference/robots.md
      - Label maps: reference/label-maps.md
      - Hand scripts: reference/hand-scripts.md
      - Limits on input: reference/limits.md
      - Recordings: recording-format.md
      - Model folders: model-format.md
      - Landmarks: landmarks.md
  - Figures: figures.md
  - How it was chosen: design.md
