"""Numerical kernels on plain arrays, below every layer that knows a plant or a law.

`metrics`: settling, energy, fuel and peaks of linear and sampled runs on
their exact solutions; `stability`: which poles count as unstable.
"""
