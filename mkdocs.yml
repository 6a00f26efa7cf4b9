# Documentation site: `mkdocs build --strict` (the `dev` extra installs mkdocs); `mkdocs serve` to preview.
# tests/test_docs_site.py builds it in strict mode, so any warning (a broken link or anchor, a page
# missing from `nav`, a nav entry without its page) fails the test suite.
site_name: robo_arena
site_description: Multi-agent robot environments (PettingZoo + pymunk) with reference baselines and a learning-cost harness
docs_dir: docs
site_dir: site
strict: true
theme:
  name: mkdocs
plugins:
  - search
  # docs/reference.md: `::: module` blocks rendered from the docstrings (the dev extra installs it)
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: null  # the docstrings are prose with RST literals, no sections to parse
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            heading_level: 3
            members_order: source
            filters: ["!^_"]
            show_signature_annotations: true
            separate_signature: true
markdown_extensions:
  - attr_list
  - toc:
      permalink: true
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
  - Environments:
      - race_v0: envs/race.md
      - predator_prey_v0: envs/predator_prey.md
      - rover_v0: envs/rover.md
      - phototaxis_v0: envs/phototaxis.md
  - Tasks:
      - race-clean-laps-v0: tasks/race-clean-laps-v0.md
      - race-clean-laps-v1: tasks/race-clean-laps-v1.md
      - race-cars-per-race-v0: tasks/race-cars-per-race-v0.md
      - hunt-v0: tasks/hunt-v0.md
      - evade-v0: tasks/evade-v0.md
      - hunt-v1: tasks/hunt-v1.md
      - evade-v1: tasks/evade-v1.md
      - rover-route-v0: tasks/rover-route-v0.md
      - phototaxis-v0: tasks/phototaxis-v0.md
      - race-cars-per-race-v1: tasks/race-cars-per-race-v1.md
      - race-cars-per-race-v2: tasks/race-cars-per-race-v2.md
      - The attempts cost rule: tasks/cost.md
      - Calibration records: tasks/calibration.md
  - Baselines:
      - Neuro-evolution: baselines/evolution.md
      - Predator-prey co-evolution: baselines/coevolution.md
      - PPO: baselines/ppo.md
      - SAC, TD3, DQN: baselines/sb3_offpolicy.md
  - Benchmarking your algorithm: benchmarking-your-algorithm.md
  - Distributed grids: distributed.md
  - Architecture: architecture.md
  - Integrations: integrations.md
  - Results: results.md
  - Performance: performance.md
  - API: api.md
  - API reference: reference.md
  - Changelog: changelog.md
