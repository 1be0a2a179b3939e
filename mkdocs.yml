site_name: scaffscan
site_description: Inspect steel scaffolds from 3D scans and check them against their design and the safety rules.
docs_dir: docs
site_dir: site
strict: true
theme:
  name: readthedocs
nav:
  - Home: index.md
  - Tutorial: tutorial.md
  - Commands: commands.md
  - Point-cloud files: formats.md
  - The report: report.md
  - "What people open: HTML, IFC, glTF, DXF, BCF": outputs.md
  - Safety rules:
      - How rules are applied: rules.md
      - "Pack en": packs/en.md
      - "Pack osha": packs/osha.md
      - "Pack hk": packs/hk.md
      - "Pack kr": packs/kr.md
  - Design drawings: drawings.md
  - Design compliance: compliance.md
  - Change since the last inspection: changes.md
  - Registering station scans: registration.md
  - "Large sites: tiles and Dask": large_sites.md
  - "Bird's-eye monitor": bev.md
  - "Semantic segmentation": segment.md
  - For researchers:
      - Simulator and benchmarks: research.md
      - "Results: as-built model": benchmarks/bench_inspect.md
      - "Results: safety rules": benchmarks/bench_rules.md
      - "Results: sheeting": benchmarks/bench_sheeting.md
      - "Results: design drawings": benchmarks/bench_design.md
      - "Results: degraded drawing sweep": benchmarks/bench_design_sweep.md
      - "Results: design compliance": benchmarks/bench_compliance.md
      - "Results: bird's-eye monitor": benchmarks/bench_bev.md
      - "Results: reader fuzzing": benchmarks/bench_fuzz.md
      - "Results: semantic segmentation": benchmarks/bench_segment.md
      - "Results: registration": benchmarks/bench_register.md
      - "Results: large sites": benchmarks/bench_large.md
  - API reference: api.md
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
hooks:
  - scripts/mkdocs_hooks.py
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
            members_order: source
            filters: ["!^_"]
            show_if_no_docstring: false
markdown_extensions:
  - toc:
      permalink: true
  - tables
  - fenced_code
