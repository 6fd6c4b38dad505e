# Conda environment for `--sdm conda` (the default runs in the project's .venv, see README).
channels:
  - conda-forge
dependencies:
  - python>=3.11
  - pip
  - pip:
      - -e ../..
