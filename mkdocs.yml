site_name: blf-harness
site_description: A verification and property-testing harness for an adaptive BLF controller of a two-link arm
docs_dir: docs
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
hooks:
  - docs/reference.py
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
nav:
  - Home: index.md
  - What the harness found: findings.md
  - Tutorials:
      - Reproduce the paper: tutorial/reproduce.md
      - Check a claim and read what it found: tutorial/check.md
  - How-to guides:
      - Run a campaign on a cluster: how-to/campaign.md
      - Write a design plug-in: how-to/design-plugin.md
      - Write STL requirements: how-to/stl.md
      - Triage a counterexample: how-to/triage.md
      - Check the claims with real actuators: how-to/torque-limits.md
      - Develop the harness: how-to/development.md
  - Explanation:
      - The architecture and its data flow: explanation/architecture.md
      - The two implementations and the re-checks: explanation/rechecks.md
      - Certified counterexamples: explanation/certification.md
      - Gap coordinates: explanation/gap-coordinates.md
      - Tolerances and margins: explanation/tolerances.md
      - Statuses, evidence and confidence: explanation/statuses.md
      - The designs and their derivation: explanation/designs.md
      - Proofs of the pointwise claims: explanation/proofs.md
      - The laws: explanation/laws.md
      - The paper's open choices: explanation/open-choices.md
      - Accuracy: explanation/accuracy.md
      - Performance: explanation/performance.md
  - Reference:
      - Commands: reference/commands.md
      - Exit statuses: reference/exit-codes.md
      - Properties and statuses: reference/properties.md
      - The paper's claims: reference/claims.md
      - The scenario space: reference/scenario-space.md
      - Laws, designs and scenarios: reference/registries.md
      - File formats: reference/file-formats.md
exclude_docs: |
  reference.py
