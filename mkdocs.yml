site_name: rotorjax
site_description: A differentiable JAX simulator of rotor-stator rub (Varney & Green 2015)
repo_name: rotorjax
docs_dir: docs
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
  palette:
    - scheme: default
      primary: indigo

# Notebooks are rendered from their stored cells (never executed here) and the benchmark
# page is a stub until it is generated: see mkdocs_hooks.py.
hooks:
  - mkdocs_hooks.py

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            show_symbol_type_heading: true
            members_order: source
            merge_init_into_class: true
            show_if_no_docstring: false
            heading_level: 3

markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.highlight
  - pymdownx.superfences

extra_javascript:
  - javascripts/mathjax.js
  - https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-mml-chtml.js

nav:
  - Home: index.md
  - Getting started: getting_started.md
  - Capabilities:
      - Simulate: simulate.md
      - A flexible rotor: flexible_rotor.md
      - "Flexible rotor: modal reduction": flexible_rotor_reduction.md
      - Journal bearings: journal_bearings.md
      - Analysis: analysis.md
      - Sweeps and cascades: sweeps.md
      - Periodic orbits: periodic_orbits.md
      - Harmonic balance: harmonic_balance.md
      - Identification: identification.md
      - Figures: plots.md
      - Result files: files.md
      - Command line: cli.md
      - Writing a model or an element: writing_a_model.md
  - Notebooks:
      - Quick start: notebooks/01_quickstart.md
      - The paper's responses: notebooks/02_paper_responses.md
      - Gravity: notebooks/03_gravity.md
      - Asymmetry: notebooks/04_asymmetry.md
      - Identification: notebooks/05_identification.md
      - Periodic orbits: notebooks/06_periodic_orbits.md
      - A probe record: notebooks/07_probe_record.md
      - Contact laws: notebooks/08_contact_laws.md
      - A flexible rotor: notebooks/09_flexible_rotor.md
  - Gallery:
      - Figures: gallery.md
      - Regime maps: gallery/regime_maps.md
      - Contact laws: gallery/contact_laws.md
      - Flexible rotor: gallery/flexible_rotor.md
  - The paper's cases: paper_comparison.md
  - Benchmarks: benchmarks.md
  - Changelog: changelog.md
