# pre-commit install   (then every commit runs these; CI runs the same commands in .ci/run)
# Local hooks use the tools pinned in constraints.txt (pip install -c constraints.txt -e ".[all]"),
# so hooks and CI agree on versions and nothing is fetched at commit time.
repos:
  - repo: local
    hooks:
      - id: ruff-check
        name: ruff check
        entry: ruff check --force-exclude
        language: system
        types_or: [python, pyi]
      - id: ruff-format
        name: ruff format --check
        entry: ruff format --check --force-exclude
        language: system
        types_or: [python, pyi]
      - id: mypy
        name: mypy
        entry: mypy
        language: system
        pass_filenames: false
        types_or: [python, pyi]
      - id: doctables
        name: generated docs tables are current
        entry: python -m tools.doctables --check
        language: system
        pass_filenames: false
        files: ^(pneumatic_gym/|docs/)
