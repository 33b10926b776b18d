site_name: fsjf
site_description: Free-floating space manipulators with free-swinging (zero-torque) joint failures
docs_dir: docs
strict: true
exclude_docs: |
  _ext/

theme:
  name: material
  features:
    - navigation.sections
    - navigation.indexes
    - content.code.copy
  palette:
    scheme: default

markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            extensions:
              - docs/_ext/rst_docstrings.py:RstDocstrings
            docstring_options:
              returns_named_value: false
              returns_multiple_items: false
              warn_missing_types: false
            docstring_style: google
            show_root_heading: true
            show_root_full_path: false
            show_source: false
            members_order: source
            show_signature_annotations: true
            separate_signature: true
            merge_init_into_class: true
            heading_level: 2

nav:
  - Home: index.md
  - User guide:
      - Conventions: conventions.md
      - The two forms: forms.md
      - Coupling and indices: coupling.md
      - Tasks, targets and verdicts: tasks.md
      - Planners: planners.md
      - Failures during a task: events.md
      - Robust control: robust.md
      - The atlas: atlas.md
      - Other arms: robots.md
      - The viewer: viewer.md
      - Fault detection: diagnosis.md
      - Identification: identification.md
  - Results:
      - results/index.md
      - Reproduction of the paper: results/reproduction.md
      - Scenarios: results/scenarios.md
      - Atlas: results/atlas.md
      - "Atlas: what a larger budget buys": results/atlas-budget.md
      - Exact tracking of track-ee: results/exact-tracking.md
      - Robustness: results/robust.md
      - Fault detection: results/diagnosis.md
      - Benchmarks: results/benchmarks.md
  - API reference:
      - api/index.md
      - Robots and states: api/robots.md
      - Coupling and indices: api/coupling.md
      - Global indices: api/analysis.md
      - Simulation and results: api/simulation.md
      - Fault detection: api/diagnosis.md
      - Identification: api/identify.md
      - Scenarios: api/scenarios.md
      - Viewer: api/viewer.md
      - Errors: api/errors.md
      - Package: api/package.md
  - Contributing: contributing.md
