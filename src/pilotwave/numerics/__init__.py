"""The bottom layer: vectorisable arithmetic for numba kernels, importing nothing of pilotwave.

``sincos`` and ``explog`` (branch-free sin/cos and log/exp that SIMD loops can vectorise),
``borrow`` (array views without reference counts for hot calls) and ``jit`` (``inlined``, the
decorator of every kernel helper). ``model`` and ``solvers`` both build on it.
"""
