site_name: mitsuba-ir
site_description: Spectral infrared camera simulator built as plugins on Mitsuba 3
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features: [navigation.sections, content.code.copy]
hooks:
  - docs/hooks/cli_reference.py
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            heading_level: 3
            members_order: source
            filters: ["!^_"]
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: [.]
      check_paths: true
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Tutorials:
      - Your own target: tutorials/own-target.md
      - Camera and noise: tutorials/camera.md
      - The SNR study: tutorials/study.md
      - Retrieval: tutorials/retrieval.md
      - Sweeps on Dask: sweeps.md
  - Using mitsuba-ir: usage.md
  - Command line: cli.md
  - The thesis in the code: thesis.md
  - Physics: physics.md
  - The atmosphere and the sun: atmosphere.md
  - Laser heating and sequences: heating.md
  - A moving engagement: moving.md
  - An example engagement: engagement.md
  - A real camera: real_camera.md
  - Plugins, errata, limits: plugins.md
  - Retrieval study: retrieval.md
  - Architecture: architecture.md
  - Layout: layout.md
  - Benchmarks: benchmarks.md
  - The crash: crash.md
  - Mutation and planted faults: mutation.md
  - API reference:
      - api/index.md
      - physics: api/physics.md
      - config: api/config.md
      - io: api/io.md
      - kernel: api/kernel.md
      - scene: api/scene.md
      - render: api/render.md
      - camera: api/camera.md
      - analysis: api/analysis.md
      - report: api/report.md
