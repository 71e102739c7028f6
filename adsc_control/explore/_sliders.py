"""A slider that says what it does to a value: it clamps a value outside
its range and refuses NaN, and reports both (the stock ipywidgets slider
does either without a word); the text of its entry and of its notes."""

import functools
import math


@functools.lru_cache(maxsize=None)
def _checked_slider(base):
    """A subclass of the ipywidgets slider class `base` whose validator
    does what the stock one does without a word: it clamps a value outside
    `bounds` and reports it, and it refuses NaN (the value stays, no change
    event, no run) and reports it, through ``report(slider, requested,
    accepted)`` (`accepted` None for a refusal)."""
    import traitlets

    class Checked(base):
        def __init__(self, *, bounds, key, report, **kwargs):
            self.bounds, self.key, self.report = bounds, key, report
            super().__init__(**kwargs)

        @traitlets.validate('value')
        def _validate_value(self, proposal):
            value = proposal['value']
            if math.isnan(value):
                if self.report is not None:
                    self.report(self, value, None)
                return self.value
            low, high = self.bounds
            if low <= value <= high:
                return value
            accepted = min(max(value, low), high)
            if self.report is not None:
                self.report(self, value, accepted)
            return accepted

    Checked.__name__ = Checked.__qualname__ = f"Checked{base.__name__}"
    return Checked


def _entry_text(value):
    """A value as its text entry shows it (4 significant digits).

    Examples
    --------
    >>> _entry_text(0.019999), _entry_text(1000)
    ('0.02', '1000')
    """
    return f"{float(value):.4g}"


def _refused(key, given, current):
    """The note on a value `given` for `key` that is not a number."""
    shown = repr(given) if isinstance(given, str) else _entry_text(given)
    return (f"{key} = {shown} is not a number: refused; {key} stays "
            f"{_entry_text(current)} and the loop was not rerun")


def _clamped(key, requested, accepted, bounds):
    """The note on a value `requested` for `key` clamped to `accepted`, the
    nearest end of `bounds`.

    Examples
    --------
    >>> _clamped('c1', 1000.0, 27.0, (0.27, 27.0))
    'c1 = 1000 is above the range of its slider, [0.27, 27]: clamped to 27'
    """
    low, high = bounds
    side = 'above' if requested > high else 'below'
    return (f"{key} = {_entry_text(requested)} is {side} the range of its "
            f"slider, [{_entry_text(low)}, {_entry_text(high)}]: clamped to "
            f"{_entry_text(accepted)}")
