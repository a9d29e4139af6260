"""A lining's life as a parameter: the lining state s in [0, 1] (0 = new, 1 = worn), its
one name, and the interpolation rule, shared by the friction table (clutch_dynamics) and
the thermal properties (clutch_thermal) so both nodes call one state by one name.

ASSUMPTION: the paper measures only the two ends of a lining's life; between them every
property is interpolated linearly, (1 - s) * new + s * worn, which gives the new and the
worn values exactly (bit for bit) at s = 0 and s = 1.
"""
import numbers

#: a lining state spelled as a name: 'state:0.3' (the form a ROS string parameter and
#: ClutchContact.lining carry)
LINING_STATE_PREFIX = 'state:'


class LiningStateError(ValueError):
    """A lining state that is not a number in [0, 1]."""


def lining_state(spec):
    """The lining state s in [0, 1] that ``spec`` names, or None if it names none.

    spec : a number, or a string ``'state:<number>'``. Anything else ('new', 'worn', a CSV
           path) is None. Raises LiningStateError for a state that is not a number in [0, 1].
    """
    if isinstance(spec, str) and spec.startswith(LINING_STATE_PREFIX):
        text = spec[len(LINING_STATE_PREFIX):]
        try:
            state = float(text)
        except ValueError:
            raise LiningStateError(f'lining {spec!r}: {text!r} is not a number (lining state '
                                   'in [0, 1], 0 = new, 1 = worn)') from None
    elif isinstance(spec, numbers.Real) and not isinstance(spec, bool):
        state = float(spec)
    else:
        return None
    if not 0.0 <= state <= 1.0:
        raise LiningStateError(f'lining state must be in [0, 1] (0 = new, 1 = worn), got {spec!r}')
    return state


def lining_state_name(state):
    """Canonical name of lining state s: 'new' (0), 'worn' (1), else 'state:<s>' with the
    shortest digits that give s back exactly (0.30 -> 'state:0.3'), so one state has one name."""
    state = float(state)
    if state == 0.0:
        return 'new'
    if state == 1.0:
        return 'worn'
    return f'{LINING_STATE_PREFIX}{state!r}'


def between_new_and_worn(new, worn, state):
    """(1 - s) * new + s * worn (module doc): exactly new at s = 0, exactly worn at s = 1.
    Numbers or ndarrays."""
    return (1.0 - state) * new + state * worn
