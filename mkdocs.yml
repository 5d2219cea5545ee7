site_name: apollo-descent
site_description: The Apollo lunar-descent guidance of Draper report R-695 (Klumpp, 1971), flown closed-loop.
docs_dir: docs
exclude_docs: |
  hooks.py
theme:
  name: mkdocs
nav:
  - Home: index.md
  - Quick start: quickstart.md
  - Campaigns: campaigns.md
  - Notebooks and reports: reports.md
  - Command line: cli.md
  - API: api.md
  - Architecture: architecture.md
  - Equations and sources: equations.md
  - The flown computer (AGC): agc.md
  - Nomenclature: nomenclature.md
markdown_extensions:
  - attr_list
hooks:
  - docs/hooks.py
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            show_source: false
            show_root_heading: true
            heading_level: 3
            docstring_style: sphinx
            members_order: source
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
