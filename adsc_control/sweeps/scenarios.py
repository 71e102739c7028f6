"""Scenario lists: grids and random fault scenarios from a seed."""

import itertools
import math
import numbers
from collections.abc import Mapping

import numpy as np

from .._validate import integer
from .fault_model import KINDS, kind_keys
from .limits import check_scenario_count

__all__ = ['grid', 'random_faults', 'RANGES']

#: Ranges `random_faults` draws each kind's constants from (uniform;
#: ``log``: log-uniform). Limits are symmetric: lower = -upper.
RANGES = {
    'saturation_upper': (5.0, 100.0, 'log'),
    'dead_zone_width': (0.0, 1.0, 'lin'),
    'backlash_width': (0.0, 0.4, 'lin'),
    'quantization_step': (0.01, 0.5, 'log'),
    'rate_limit_rate': (10.0, 1000.0, 'log'),
}


def grid(*scenarios, **axes):
    """Every combination of some values: a full-factorial grid.

    Parameters
    ----------
    *scenarios : list of dict, optional
        Scenario lists to cross with the grid (e.g. `random_faults`):
        each of their dicts is combined with every point.
    **axes : sequence
        Scenario keys and their values (``tau3=[0.02, 0.05]``); the
        first varies slowest.

    Returns
    -------
    list of dict
        One scenario per combination, in order.

    Raises
    ------
    SweepSizeError
        If the combinations would not fit in the memory available.

    Examples
    --------
    >>> grid(tau3=[0.02, 0.05], c1=[2.0, 3.0])[:2]
    [{'tau3': 0.02, 'c1': 2.0}, {'tau3': 0.02, 'c1': 3.0}]
    """
    lists = []
    for k, given in enumerate(scenarios):
        if isinstance(given, Mapping) or isinstance(given, (str, bytes)):
            raise TypeError(f"scenarios[{k}] must be a list of dicts; got "
                            f"{given!r}")
        given = list(given)
        bad = [s for s in given if not isinstance(s, Mapping)]
        if bad:
            raise TypeError(f"scenarios[{k}] must hold dicts; got "
                            f"{bad[0]!r}")
        lists.append(given)
    names, values = [], []
    for key, options in axes.items():
        if isinstance(options, (str, bytes, Mapping)) \
                or not hasattr(options, '__iter__'):
            raise TypeError(f"{key} must be a sequence of values; got "
                            f"{options!r}")
        options = list(options)
        if not options:
            raise ValueError(f"{key} must have at least one value; got "
                             f"an empty sequence")
        names.append(key)
        values.append([_plain(v) for v in options])
    if not names and not lists:
        raise ValueError("grid needs at least one axis, e.g. "
                         "grid(tau3=[0.02, 0.05])")
    check_scenario_count("grid", math.prod(map(len, lists + values)))
    out = []
    for parts in itertools.product(*lists, *values):
        scenario = {}
        for part in parts[:len(lists)]:
            scenario.update(part)
        scenario.update(zip(names, parts[len(lists):]))
        out.append(scenario)
    return out


def _plain(value):
    """numpy scalars as Python numbers (for tidy tables and reprs)."""
    if isinstance(value, np.generic):
        return value.item()
    return value


_count = integer


def _interval(name, value, low=-math.inf):
    try:
        a, b = (float(v) for v in value)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be a pair (low, high); got "
                        f"{value!r}") from None
    if not (math.isfinite(a) and math.isfinite(b) and low <= a <= b):
        raise ValueError(f"{name} must be finite with {low:g} <= low <= "
                         f"high; got {value!r}")
    return a, b


def _draw(rng, low, high, scale='lin'):
    if scale == 'log' and low > 0:
        return float(math.exp(rng.uniform(math.log(low), math.log(high))))
    return float(rng.uniform(low, high))


def random_faults(n, seed=0, *, kinds=None, t1=(0.0, 15.0),
                  rho=(0.1, 1.0), f0=0.1, varying=0.5):
    """Random actuator-fault scenarios, reproducible from a seed.

    Scenario k has its own random stream (``SeedSequence(seed)`` spawned
    n ways), so it is the same whatever n is. Each draws:

    - ``fault``: a kind of `adsc_control.faults.FAULTS` (or of `kinds`);
    - ``t1``: the onset, uniform on `t1` (seconds);
    - ρ(t): constant, uniform on `rho`, or (with probability `varying`)
      a sinusoid between two such values: ``rho`` (mean), ``rho_amp``,
      ``rho_freq`` (0.2..2 rad/s), ``rho_phase``;
    - f0(t): constant, uniform on [-f0, f0], or (probability `varying`)
      ``f0_amp`` sin(``f0_freq`` t + ``f0_phase``), 0.2..3 rad/s;
    - the kind's own constants, from `RANGES`.

    Kind ``loss_of_effectiveness`` has no bias (f0 = 0), ``bias`` no loss
    (ρ = 1); every other kind acts on ρ(t) u + f0(t).

    Parameters
    ----------
    n : int
        Number of scenarios.
    seed : int, optional
        Seed of the random streams.
    kinds : sequence of str, optional
        Fault kinds to draw from (default every kind of FAULTS; also
        ``'actuator_fault'``, the model (2) alone).
    t1 : (float, float), optional
        Range of the onset in seconds.
    rho : (float, float), optional
        Range of the effectiveness, within (0, 1].
    f0 : float, optional
        Largest absolute value of the bias.
    varying : float, optional
        Probability that ρ (and, independently, f0) varies in time.

    Returns
    -------
    list of dict
        Scenarios for `adsc_control.sweep`.

    Raises
    ------
    SweepSizeError
        If n scenarios would not fit in the memory available.
    """
    n = _count("n", n)
    check_scenario_count("n", n)        # before drawing a stream each
    seed = _count("seed", seed, minimum=0)
    if kinds is None:
        kinds = KINDS[1:]
    if isinstance(kinds, str):
        kinds = (kinds,)
    kinds = tuple(kinds)
    bad = [k for k in kinds if k not in KINDS]
    if bad or not kinds:
        raise ValueError(f"kinds must be names from {list(KINDS)}; got "
                         f"{list(kinds)!r}")
    t1 = _interval("t1", t1, low=0.0)
    rho = _interval("rho", rho)
    if not (0 < rho[0] <= rho[1] <= 1):
        raise ValueError(f"rho must satisfy 0 < low <= high <= 1; got "
                         f"{rho!r}")
    if isinstance(f0, bool) or not isinstance(f0, numbers.Real) \
            or not 0 <= f0 < math.inf:
        raise ValueError(f"f0 must be a finite number >= 0; got {f0!r}")
    if isinstance(varying, bool) or not isinstance(varying, numbers.Real) \
            or not 0 <= varying <= 1:
        raise ValueError(f"varying must be a probability in [0, 1]; got "
                         f"{varying!r}")
    streams = np.random.SeedSequence(seed).spawn(n)
    return [_scenario(np.random.default_rng(s), kinds, t1, rho, float(f0),
                      float(varying)) for s in streams]


def _scenario(rng, kinds, t1, rho, f0, varying):
    kind = kinds[int(rng.integers(len(kinds)))]
    s = {'fault': kind, 't1': _draw(rng, *t1)}
    if rng.random() < varying:
        lo, hi = sorted(_draw(rng, *rho) for _ in range(2))
        s.update(rho=(lo + hi) / 2, rho_amp=(hi - lo) / 2,
                 rho_freq=_draw(rng, 0.2, 2.0),
                 rho_phase=_draw(rng, 0.0, 2 * math.pi))
    else:
        s.update(rho=_draw(rng, *rho), rho_amp=0.0, rho_freq=1.0,
                 rho_phase=0.0)
    if rng.random() < varying:
        s.update(f0=0.0, f0_amp=_draw(rng, -f0, f0),
                 f0_freq=_draw(rng, 0.2, 3.0),
                 f0_phase=_draw(rng, 0.0, 2 * math.pi))
    else:
        s.update(f0=_draw(rng, -f0, f0), f0_amp=0.0, f0_freq=1.0,
                 f0_phase=0.0)
    if kind == 'loss_of_effectiveness':
        s.update(f0=0.0, f0_amp=0.0, f0_freq=1.0, f0_phase=0.0)
    elif kind == 'bias':
        s.update(rho=1.0, rho_amp=0.0, rho_freq=1.0, rho_phase=0.0)
    for key in kind_keys(kind):
        if key == 'saturation_lower':
            continue
        if key in RANGES:
            s[key] = _draw(rng, *RANGES[key])
    if kind == 'saturation':
        s['saturation_lower'] = -s['saturation_upper']
    return s
