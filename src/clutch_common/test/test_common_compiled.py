"""clutch_common.compiled: a numba function's entry point computes what its dispatcher does;
only a contiguous float64 row is handed to one."""
import numpy as np
from numba import njit

from clutch_common.compiled import contiguous_float64, entry_point


@njit(cache=False, _nrt=False)
def scaled_sum(values, factor, out):
    out[0] = values.sum() * factor
    return out[0] > 0.0


def test_the_entry_point_computes_what_the_dispatcher_computes():
    values, out, expected = np.arange(5.0), np.zeros(1), np.zeros(1)
    call = entry_point(scaled_sum, values, 2.5, out)
    assert call is not scaled_sum
    assert call(values, 2.5, out) == scaled_sum(values, 2.5, expected)
    assert out.tobytes() == expected.tobytes()


def test_only_a_contiguous_float64_row_is_taken_for_the_entry_points_type():
    record = np.zeros((3, 8))
    assert contiguous_float64(record[1]) and contiguous_float64(np.zeros(4))
    assert not contiguous_float64(record[:, 1])                  # a strided column
    assert not contiguous_float64(np.zeros(4, dtype=np.float32))
    assert not contiguous_float64(np.zeros(4).astype('>f8'))     # big-endian: another type
