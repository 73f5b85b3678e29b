"""The one place that holds numba's compilation flags.

Every kernel in the package is compiled with ``@njit(**JIT_FLAGS)`` (serial loops) or
``@njit(**PARALLEL_JIT_FLAGS)`` (loops over particles written with ``numba.prange``).
``cache=True`` stores the machine code next to the sources, so a second Python session
does not compile again.
"""
JIT_FLAGS = dict(cache=True, nogil=True, fastmath=False, error_model="numpy")
PARALLEL_JIT_FLAGS = dict(JIT_FLAGS, parallel=True)
