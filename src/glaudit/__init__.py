"""glaudit: calibration-first reward-component auditing of RL greenhouse control.

A thin package behind the notebooks in ``notebooks/``: AGC data (:mod:`glaudit.data`),
profiles and reproduction (:mod:`glaudit.reproduce`) and the command line (:mod:`glaudit.cli`).
"""
__version__ = "0.1.0"
