"""Minimal outside baselines: numpy and compiled CasADi written from docs/model.md, no cdpr import.

Each module has one function per baseline that takes plain arrays (the parameters of a robot as
numbers, see :mod:`baselines.common`) and returns ``{"answers": ..., "seconds": ...}``; the
benchmarks time cdpr against them in the same run, and ``tests/test_baselines.py`` checks that
they compute what cdpr computes.
"""
