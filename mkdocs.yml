site_name: pncag
site_description: Proportional-navigation collision avoidance guidance (Han & Bang, 2004)
docs_dir: docs
site_dir: site
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
nav:
  - Home: index.md
  - Theory: theory.md
  - Theory in 3-D: theory-3d.md
  - The robust PNCAG: theory-robust.md
  - Paper notes: paper-notes.md
  - Reproduced results: results.md
  - Engine and benchmarks: engine.md
  - Methods: methods.md
  - Comparison: comparison.md
  - BlueSky: bluesky.md
  - NASA DAIDALUS: daidalus.md
  - Scenario files: scenarios.md
  - Encounter models: encounter-model.md
  - Safety campaigns: campaign.md
  - Traffic: traffic.md
  - Learning environments: learning.md
  - Command line: cli.md
  - Command-line reference: cli-reference.md
  - What pncag rejects: rejects.md
  - Layout: layout.md
  - API reference: api.md
  - References: references.md
markdown_extensions:
  - tables
  - admonition
  - toc:
      permalink: true
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            heading_level: 3
            members_order: source
