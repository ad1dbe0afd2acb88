"""Compiled kernels on plain float64 arrays in SI units.

``core`` imports only numpy, numba and math. The stage packages (``body``, ``dynamics``,
``observe``, ``invert``) wrap these kernels with validation, units and documentation.
"""
