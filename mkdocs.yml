# The docs site: `.venv/bin/mkdocs serve` (live preview) or `.venv/bin/mkdocs build --strict`.
# The notebooks are rendered with their stored outputs; nothing is executed at build time.
site_name: pik-kernel
site_description: >-
  Physical reasoning by Bayesian optimization: the Causal-PIK kernel and a faithful Virtual
  Tools engine
docs_dir: docs
exclude_docs: hooks/
hooks:
  - docs/hooks/sphinx_roles.py

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight

nav:
  - Home: index.md
  - Guide:
      - Architecture: architecture.md
      - Puzzle format: format.md
      - The engine: engine.md
      - The kernel: kernel.md
      - The dynamics network: dynamics.md
      - PHYRE-1B: phyre.md
      - Agents and the benchmark: agents.md
      - Results: results.md
      - Results history: results-history.md
      - The API in one page: api.md
  - Notebooks:
      - Solve one level: examples/01_solve_one_level.ipynb
      - The kernel in BoTorch: examples/02_kernel_in_botorch.ipynb
      - Kernel vs RBF: examples/03_kernel_vs_rbf.ipynb
      - A Gymnasium environment: examples/04_gym_env.ipynb
  - API reference:
      - reference/index.md
      - puzzles:
          - reference/puzzles/world.md
          - reference/puzzles/score.md
          - reference/puzzles/render.md
          - reference/puzzles/families.md
          - reference/puzzles/gym.md
      - pik_kernel:
          - reference/pik_kernel/kernels.md
          - reference/pik_kernel/effects.md
          - reference/pik_kernel/dynamics.md
          - reference/pik_kernel/agents.md
          - reference/pik_kernel/episode.md
          - reference/pik_kernel/posterior.md
          - reference/pik_kernel/bench.md
  - Tables:
      - Fidelity: fidelity.md
      - Coverage: coverage.md
      - Speed: speed.md
      - Results table: results-table.md

markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences:
      custom_fences:
        - name: mermaid
          class: mermaid
          format: !!python/name:pymdownx.superfences.fence_code_format

plugins:
  - search
  - mkdocs-jupyter:
      execute: false
      cache: false  # nothing written into the tree; a build converts the four in seconds
      include: ["examples/*.ipynb"]
  - mkdocstrings:
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: google
            # The docstrings document "x, y: ..." together and type in the signature only.
            docstring_options:
              warn_unknown_params: false
              warn_missing_types: false
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            heading_level: 2
            members_order: source
            filters: ["!^_"]
            merge_init_into_class: true
            show_signature_annotations: true
            separate_signature: true

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
