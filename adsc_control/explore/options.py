"""What the explorer's controls offer: the fault drop-down and the slider
ranges.

`FAULT_LABELS` is the drop-down of fault blocks (key -> label), in the
order `DEFAULT_FAULTS`; `slider_range` lays the slider of a parameter
around its value. The private helpers map a drop-down key to a fresh
fault block and a case's own fault block back to its key.

Examples
--------
>>> DEFAULT_FAULTS[:3]
('paper', 'constant', 'healthy')
>>> slider_range('tau3', 0.02)
(0.001, 0.1, True)
"""

from ..cases import paper_case
from ..faults import FAULTS, actuator_fault

__all__ = ['FAULT_LABELS', 'DEFAULT_FAULTS', 'slider_range']

#: The fault drop-down: key -> label. ``paper``, ``constant`` and
#: ``healthy`` are `actuator_fault` blocks; the others are the factories of
#: `adsc_control.faults.FAULTS` with their default constants.
FAULT_LABELS = {
    'paper': 'paper (2): ρ = 0.5 + 0.45 sin t, f0 = 0.01 sin t',
    'constant': 'constant (2): ρ u + f0',
    'healthy': 'healthy: v = u',
    **{name: name.replace('_', ' ') for name in FAULTS},
}

#: The order of the drop-down.
DEFAULT_FAULTS = tuple(FAULT_LABELS)

# Slider ranges by parameter: (low, high, log) as factors of the value for
# a log slider, absolute bounds for a linear one.
_RANGES = {
    'c': (0.1, 10.0, True), 'tau': (0.05, 5.0, True),
    'vartheta': (0.05, 20.0, True), 'mu': (0.1, 10.0, True),
    'pi': (0.01, 10.0, True), 'Phi': (0.01, 100.0, True),
    'eta': (0.01, 100.0, True),
    # fault constants
    'rho': (0.05, 1.0, False), 'f0': (-0.5, 0.5, False),
    'b': (-1.0, 1.0, False), 'lower': (-200.0, -1.0, False),
    'upper': (1.0, 200.0, False), 'width': (0.05, 20.0, True),
    'step': (0.01, 100.0, True), 'rate': (0.01, 100.0, True),
    'tau_fault': (0.2, 10.0, True),
}

_SYMBOLS = {'c': 'c', 'tau': 'τ', 'Phi': 'Φ', 'eta': 'η', 'vartheta': 'ϑ',
            'mu': 'μ', 'pi': 'π', 'rho': 'ρ', 'f0': 'f0', 'b': 'bias b',
            'lower': 'lower', 'upper': 'upper', 'width': 'width w',
            'step': 'step q', 'rate': 'rate r'}

# the design sliders, in this order, where the case's loop has them
_DESIGN = ('c', 'tau', 'vartheta', 'mu', 'pi', 'Phi', 'eta')


def _family(key):
    """('tau', 3) for 'tau3', ('mu', None) for 'mu'."""
    stem = key.rstrip('0123456789')
    return stem, (int(key[len(stem):]) if stem != key else None)


def slider_range(key, value, fault=False):
    """Bounds of the slider of parameter `key` around `value`.

    Returns ``(low, high, log)``: a log slider spans the value times the
    factors of its family (τ_i: value/20 .. 5 value, rounded to powers of
    ten for the paper's 0.02), a linear one has fixed bounds that include
    the value.

    Examples
    --------
    >>> slider_range('c1', 2.7)
    (0.27, 27.0, True)
    >>> slider_range('rho', 0.5, fault=True)
    (0.05, 1.0, False)
    """
    stem, _ = _family(key)
    if fault and stem == 'tau':
        stem = 'tau_fault'
    low, high, log = _RANGES.get(stem, (0.1, 10.0, value > 0))
    if not log:
        return min(low, value), max(high, value), False
    if value <= 0:
        raise ValueError(f"a log slider needs a positive value; {key} = "
                         f"{value!r}")
    lo, hi = value * low, value * high
    # round the ends to 2 significant digits (τ: 0.001 .. 0.1)
    return float(f"{lo:.2g}"), float(f"{hi:.2g}"), True


def _slider_label(key, fault=None):
    """The label of the slider of `key`: 'τ3', 'ϑ', 'bias b'; a fault's
    time constant is 'τ_' and the first letter of the fault's name."""
    stem, i = _family(key)
    if fault is not None:
        if key == 'tau':
            return 'τ_' + fault.name[0]
        return _SYMBOLS.get(key, key)
    return _SYMBOLS[stem] + ('' if i is None else str(i))


def _fault_block(key):
    """A fresh fault block of kind `key` with its default constants."""
    if key == 'paper':
        return paper_case(1).fault      # ρ(t), f0(t) of Section 5, t1 = 5
    if key == 'constant':
        return actuator_fault(rho=0.5, f0=0.0, t1=5.0)
    if key == 'healthy':
        return actuator_fault()
    return FAULTS[key]()


def _case_fault_key(fault):
    """The drop-down key of a case's own fault block."""
    p = fault.params
    if 'rho' not in p and 'f0' not in p and 'v' in fault.output_labels \
            and 'rho' in fault.output_labels:
        return 'paper'
    if 'rho' in fault.output_labels:
        if p.get('rho') == 1.0 and p.get('f0', 0.0) == 0.0:
            return 'healthy'
        return 'constant'
    return fault.name if fault.name in FAULTS else None
