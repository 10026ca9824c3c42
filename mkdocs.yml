# The documentation site: pip install -e '.[docs]' && mkdocs serve   (CI: mkdocs build --strict)
site_name: ggl
site_description: A declarative YAML scene renderer on a headless OpenGL core
docs_dir: docs
site_dir: site

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.suggest
  palette:
    - media: "(prefers-color-scheme: light)"
      scheme: default
      toggle:
        icon: material/brightness-7
        name: Switch to dark mode
    - media: "(prefers-color-scheme: dark)"
      scheme: slate
      toggle:
        icon: material/brightness-4
        name: Switch to light mode

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.details

plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: ["."]
          options:
            docstring_style: google
            show_source: false
            members_order: source
            show_root_heading: true
            separate_signature: true
            show_signature_annotations: true

# Generated pages: the gallery (every scene in scenes/ with its goldens) and the scene keys
# (from schemas/scene.schema.json). Neither is a file under docs/.
hooks:
  - docs/hooks/gallery.py
  - docs/hooks/scene_keys.py

# Not pages: the hooks and the scripts that make the pictures.
exclude_docs: |
  hooks/
  *.py
  __pycache__/

validation:
  links:
    anchors: warn

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Scene files: scene-files.md
  - Guides:
      - "Effects: sky, fog, transparency, shadows": effects.md
      - Physically based shading: pbr.md
      - Particles: particles.md
      - "Motion: tracks, rigs, framing": motion.md
      - "Sequences: frames, GIF, MP4": sequences.md
      - Composition: composition.md
      - "Model files: glTF, PLY, STL": model-files.md
      - "Assets: OBJ, MTL, textures": assets.md
      - "Live preview: ggl watch": watch.md
  - Command line: command-line.md
  - Python API: python-api.md
  - API reference: api-reference.md
  - Golden tests: golden-tests.md
  - Cluster: cluster.md
  - Architecture: architecture.md
  - Scene keys reference: scene-keys.md
  - Gallery: gallery.md
  - Benchmarks: benchmarks.md
  - Contributing: contributing.md
