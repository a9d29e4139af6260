"""A numba-compiled function called without its dispatcher (no rclpy; numba not imported).

A call through an @njit function's dispatcher first works out the numba type of every
argument (to pick or compile the version for those types): for the driveline kernel's
twenty arrays about 5 us a call, a third of the kernel's own time in a 1 kHz period. A
compiled version's entry point converts the arguments for its own types without asking
what they are. The 1 kHz paths (a period of the dynamics node, a thermal step) keep the
entry point of the one version they use and call it with arguments of those types only:
the arrays they own, floats, and nothing else; a caller's row array only when it is one
(contiguous_float64), and otherwise through the dispatcher.
"""
import numpy as np

_FLOAT64 = np.dtype(np.float64)


def entry_point(dispatcher, *args):
    """The compiled version of dispatcher for the types of args (compiled now, or loaded
    from numba's cache): a callable taking arguments of exactly those types, unchecked.
    With numba's JIT switched off (NUMBA_DISABLE_JIT) the Python function itself."""
    if not hasattr(dispatcher, 'compile'):
        return dispatcher
    return dispatcher.compile(tuple(dispatcher.typeof_pyval(arg) for arg in args))


def contiguous_float64(array):
    """True for a 1-D contiguous float64 array: the row type an entry point of the 1 kHz
    paths is made for (any other array goes through the dispatcher)."""
    return array.strides == (8,) and array.dtype is _FLOAT64
