site_name: deckland
site_description: >-
  Fast simulator, benchmark and agents for vision-based drone landing on the moving deck
  of an unmanned surface vessel
docs_dir: docs
# scripts/test.sh builds into build/site (ignored by git): mkdocs build --strict --site-dir build/site

theme:
  name: material
  features:
    - navigation.sections
    - navigation.indexes
    - navigation.top
    - content.code.copy
    - search.highlight
  palette:
    - scheme: default
      toggle:
        icon: material/brightness-7
        name: Dark mode
    - scheme: slate
      toggle:
        icon: material/brightness-4
        name: Light mode

# docs/figures/NAME.md are the tables `deckland figures` measures (bash scripts/figures.sh),
# each under its provenance line; the pages include them (pymdownx.snippets, `--8<--`), so
# they are not pages of their own and no figure is typed into a page by hand.
exclude_docs: |
  figures/

validation:
  nav:
    omitted_files: warn
    not_found: warn
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn

markdown_extensions:
  - tables
  - toc:
      permalink: true
  - admonition
  - attr_list
  - md_in_html
  - pymdownx.details
  - pymdownx.highlight
  - pymdownx.inlinehilite
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: [docs]
      check_paths: true

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          # Static analysis with griffe: deckland is not imported (no numba/torch needed).
          paths: [.]
          options:
            allow_inspection: false
            # The env docstrings are plain markdown ("## Observation", tables).
            docstring_style: null
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            show_bases: true
            members: false
            heading_level: 2

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Environments:
      - environments/index.md
      - Landmark detection: environments/detection.md
      - Vertical descent: environments/descent.md
      - Landing: environments/landing.md
      - Continuous landing: environments/continuous.md
  - Simulator: simulator.md
  - Classic pipeline:
      - Overview: classic.md
      - "Flight: static": classic/static/summary.md
      - "Flight: ugv-straight": classic/ugv-straight/summary.md
      - "Flight: ugv-rotate": classic/ugv-rotate/summary.md
      - "Flight: usv-roll": classic/usv-roll/summary.md
      - "Flight: usv-pitch": classic/usv-pitch/summary.md
      - "Flight: usv-roll-pitch": classic/usv-roll-pitch/summary.md
  - Learning agents: training.md
  - Shipped models: models.md
  - Benchmark: benchmark.md
  - Speed: speed.md
  - Architecture: architecture.md
  - Changelog: changelog.md
