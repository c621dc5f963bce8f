# conda environment for glaudit. The exact pins live in requirements.lock (installed by pip);
# this file only provides Python 3.11 and pip. Use: conda env create -f environment.yml
name: glaudit
channels:
  - conda-forge
dependencies:
  - python=3.11
  - pip
  - pip:
      - -r requirements.lock
      - -e .
