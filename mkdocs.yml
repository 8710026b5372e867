site_name: nhtrack
site_description: Adaptive neural-network tracking control of uncertain nonholonomic robots
docs_dir: docs
site_dir: site
strict: true
exclude_docs: |
  hooks/
hooks:
  - docs/hooks/nhtrack_docs.py
theme:
  name: material
  features:
    - content.code.copy
    - navigation.sections
nav:
  - Getting started: index.md
  - Reading the paper: paper.md
  - Scenarios: scenarios.md
  - Beyond the paper: beyond.md
  - Using the controller on your robot: robot.md
  - Many runs: batch.md
  - The ablation: ablation.md
  - Performance: performance.md
  - Python API: python.md
  - Rust API: rust.md
  - Adding a robot: adding_a_robot.md
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [python]
          options:
            docstring_style: null
            show_if_no_docstring: true
            allow_inspection: false
            show_source: false
            show_root_heading: true
            members_order: source
            filters: ["!^_"]
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
