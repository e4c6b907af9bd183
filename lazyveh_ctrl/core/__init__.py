"""Numeric kernels: pure numpy/scipy, SI units, vectorised.

No python-control, matplotlib or sympy here (an import-linter contract).
"""
