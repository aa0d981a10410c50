site_name: auv-allocation
site_description: Thruster allocation and fault-tolerant tracking for underwater vehicles (Odin AUV reference)
docs_dir: docs
site_dir: site
theme:
  name: readthedocs
# the README is the home page (docs/hooks.py reads it and points its docs/... links into docs_dir)
hooks:
  - docs/hooks.py
exclude_docs: |
  hooks.py
nav:
  - Home: index.md
  - Allocators: allocators.md
  - Equations: equations.md
  - Paper errata: paper-errata.md
  - Solver facts: solver-facts.md
  - BlueROV2 Heavy campaign: heavy-campaign.md
  - Your vehicle: your-vehicle.md
  - API reference:
      - allocators: api/allocators.md
      - qpso: api/qpso.md
      - plant: api/plant.md
      - controllers: api/controllers.md
      - closedloop: api/closedloop.md
      - benchmarks: api/benchmarks.md
      - auv_alloc: api/auv_alloc.md
markdown_extensions:
  - tables
  - toc:
      permalink: true
  - admonition
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.snippets:
      check_paths: true
  - pymdownx.superfences
extra_javascript:
  - javascripts/mathjax.js
  - https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-mml-chtml.js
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
            show_submodules: false
            members_order: source
            merge_init_into_class: true
            show_if_no_docstring: false
            filters: ["!^_"]
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
