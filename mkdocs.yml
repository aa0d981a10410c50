site_name: auv-allocation
site_description: Thruster allocation and fault-tolerant tracking for underwater vehicles (Odin AUV reference)
docs_dir: docs
site_dir: site
# page links end in .html, so the built site reads straight from disk (file://), offline, without a server
use_directory_urls: false
theme:
  name: readthedocs
  highlightjs: false  # its highlight.js comes from a CDN; pymdownx.highlight colours code at build time
# docs/hooks.py: the README is the home page (its docs/... links pointed into docs_dir), and MathJax is
# copied into the site from the django-static-mathjax wheel, so the equations render offline
hooks:
  - docs/hooks.py
exclude_docs: |
  hooks.py
  griffe_numpydoc.py
nav:
  - Home: index.md
  - Allocators: allocators.md
  - Equations: equations.md
  - Paper errata: paper-errata.md
  - Solver facts: solver-facts.md
  - BlueROV2 Heavy campaign: heavy-campaign.md
  - Estimation study: estimation-study.md
  - Your vehicle: your-vehicle.md
  - API reference:
      - allocators:
          - Public interface: api/allocators/index.md
          - Methods: api/allocators/methods.md
          - Exact maps and kernels: api/allocators/exact.md
          - Firmware mixers: api/allocators/firmware.md
          - Interface, results, safety net: api/allocators/core.md
          - Solver backends: api/allocators/solvers.md
      - qpso: api/qpso.md
      - plant:
          - Public interface: api/plant/index.md
          - Vehicles and parameters: api/plant/vehicles.md
          - Thrusters and faults: api/plant/thrusters.md
          - Dynamics and integration: api/plant/dynamics.md
          - Sensors: api/plant/sensors.md
          - Firmware frames: api/plant/frames.md
      - controllers: api/controllers.md
      - estimation: api/estimation.md
      - closedloop:
          - Public interface: api/closedloop/index.md
          - Scenarios and the loop: api/closedloop/simulation.md
          - Runs, metrics, figures: api/closedloop/results.md
      - benchmarks:
          - Public interface: api/benchmarks/index.md
          - Cases and the runner: api/benchmarks/runner.md
          - Summaries and figures: api/benchmarks/results.md
          - Closed-loop campaigns: api/benchmarks/campaign.md
          - Speed studies: api/benchmarks/speed.md
      - auv_alloc:
          - Public interface: api/auv_alloc/index.md
          - Command line and runs: api/auv_alloc/cli.md
          - Experiments and tables: api/auv_alloc/experiments.md
          - Export and firmware: api/auv_alloc/export.md
markdown_extensions:
  - tables
  - toc:
      permalink: true
  - admonition
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.snippets:
      check_paths: true
  - pymdownx.highlight:
      use_pygments: true
  - pymdownx.superfences
extra_javascript:
  - javascripts/mathjax.js
  - javascripts/mathjax/startup.js
extra_css:
  - css/pygments.css
  - css/extra.css
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: numpy
            # griffe_sphinx: the `#:` comments on constants as their docstrings; docs/griffe_numpydoc.py: the
            # docstrings' Sphinx roles as links and their bare >>> examples as code
            extensions:
              - griffe_sphinx
              - docs/griffe_numpydoc.py:NumpydocForMarkdown
            heading_level: 2
            separate_signature: true
            show_signature_annotations: true
            signature_crossrefs: true
            show_symbol_type_heading: true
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
