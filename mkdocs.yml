# The documentation site: make docs (mkdocs build --strict into build/site/); the pages are docs/*.md
site_name: hypersonic-cosim
site_description: FMI 2.0 FMUs of a hypersonic vehicle and a robust adaptive sliding controller, an SSP master
docs_dir: docs
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy

# the FMU pages include their signal tables (generated: python -m hypersonic_cosim.builder.signal_tables)
# through snippets; the generated files are no pages of their own
exclude_docs: |
  fmus/*-signals.md

markdown_extensions:
  - tables
  - toc:
      permalink: true
  - admonition
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: [docs]
      check_paths: true

# every broken link, unknown anchor and page left out of the nav is a warning; --strict makes it an error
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
  - Quick start: quickstart.md
  - FMUs:
      - Plant: fmus/plant.md
      - Native FMUs (C, Windows): fmus/native.md
      - Native plant: fmus/native-plant.md
      - Controller: fmus/controller.md
      - Reference generator: fmus/reference.md
      - Coupled masses: fmus/coupled-masses.md
  - Using it:
      - Master (Python API): master.md
      - Command line: cli.md
      - Monte Carlo campaigns: campaigns.md
      - Controller exporter: exporter.md
      - Errors: errors.md
      - Other FMI tools: interoperability.md
      - Performance: performance.md
      - Field cases: field-cases.md
  - Design:
      - Layout and layers: design.md
      - Adding a plant FMU: adding-a-plant.md
  - Theory:
      - The method: method.md
      - Derivation: derivation.md
      - Plant model: plant-model.md
      - Differentiator: differentiator.md
