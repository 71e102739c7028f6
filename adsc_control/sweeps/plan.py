"""What a sweep runs: its target, each scenario made a job.

A job is ``(index, structure, params, initial, t_final)``: which closed
loop (``None``: the target's own; ``('kind', name)``: the target's with
the fault of a kind, see `fault_model`; ``('block', j)``: with the j-th
fault block given), the run-time ``params`` of `simulate`, initial-state
entries by name, and the horizon (None: the target's).
"""

import dataclasses
import difflib
import math
import numbers
from collections.abc import Mapping

import numpy as np

import control

from ..cases import _MAX_POINTS, PaperCase
from ..simulation import check_param_keys, param_keys
from .fault_model import KINDS, MODEL_KEYS, kind_keys

__all__ = ['ClosedLoop', 'Target', 'resolve', 'DESIGN_KEYS']

#: `paper_case` overrides that change the design (run-time params).
DESIGN_KEYS = ('c', 'eps', 'mu', 'vartheta', 'eta', 'Phi', 'tau', 'pi',
               'theta0', 'delta0', 'b0')
_FAULT_KEYS = frozenset(MODEL_KEYS) | {'t1', 't2'}
_PAPER_T1 = 5.0             # the paper's onset, for a case without fault
_STEP = 0.01                # the step of PaperCase.timepts


@dataclasses.dataclass(eq=False)
class ClosedLoop:
    """A closed loop to sweep, with its initial state and time points.

    Attributes
    ----------
    system : control.NonlinearIOSystem
        A system without inputs with an output ``e`` (e.g. from
        `adsc_closed_loop`); ``u`` and ``delta_hat`` are used if present.
    initial_state : array_like
        Its initial state.
    timepts : array_like
        Output times.
    """

    system: object
    initial_state: object
    timepts: object


class Target:
    """A sweep's target, normalized: a PaperCase or ClosedLoop."""

    def __init__(self, case):
        if isinstance(case, tuple) and len(case) == 3:
            case = ClosedLoop(*case)
        if isinstance(case, PaperCase):
            self.case, self.system = case, case.closed_loop
            self.x0 = np.asarray(case.initial_state, dtype=float)
            self.timepts = case.timepts()
            fault = set(case.fault.params)
            self.t1 = _onset(case)
        elif isinstance(case, ClosedLoop):
            self.case, self.system = None, case.system
            if not isinstance(case.system, control.NonlinearIOSystem):
                raise TypeError(f"case.system must be a control."
                                f"NonlinearIOSystem; got {case.system!r}")
            self.x0 = np.asarray(case.initial_state, dtype=float).ravel()
            self.timepts = np.asarray(case.timepts, dtype=float).ravel()
            if self.x0.size != case.system.nstates:
                raise ValueError(f"case.initial_state must have "
                                 f"{case.system.nstates} entries; got "
                                 f"{self.x0.size}")
            fault, self.t1 = set(), 5.0
        else:
            raise TypeError(f"case must be a PaperCase (paper_case(1)), a "
                            f"ClosedLoop or a tuple (system, "
                            f"initial_state, timepts); got "
                            f"{type(case).__name__}")
        self.obj = case
        labels = list(self.system.output_labels)
        if 'e' not in labels:
            raise ValueError(f"case must have an output 'e' (the tracking "
                             f"error); '{self.system.name}' has {labels}")
        self.params = frozenset(param_keys(self.system))
        self.loop_params = self.params - fault
        states = list(self.system.state_labels)
        self.states = frozenset(states) | {s.split('[')[0] for s in states}
        self.T = float(self.timepts[-1])

    def points(self, t_final):
        """Output points of a run to `t_final` (None: the target's)."""
        if t_final is None:
            return len(self.timepts)
        return int(round(t_final / _STEP)) + 1

    def allowed(self, structure, blocks):
        """Run-time parameter keys of a structure's closed loop."""
        if structure is None:
            return self.params
        what, which = structure
        if what == 'kind':
            return self.loop_params | _FAULT_KEYS | set(kind_keys(which))
        return self.loop_params | set(blocks[which].params)


def _onset(case):
    """When a fault kind swapped into `case` starts: the case's t1.

    A case without a fault (``paper_case(3)``, ``fault=False``: ρ = 1,
    f0 = 0, whose t1 = 0 means nothing) gives the paper's 5 s.
    """
    params = case.fault.params
    t1 = params.get('t1')
    if t1 is None:
        return _PAPER_T1
    # a rho(t) or f0(t) function is not a parameter: absent from params
    identity = set(params) == {'t1', 'rho', 'f0'} \
        and params['rho'] == 1.0 and params['f0'] == 0.0
    return _PAPER_T1 if identity else float(t1)


def _number(where, value):
    if isinstance(value, (bool, np.bool_)) or not isinstance(
            value, numbers.Real):
        raise TypeError(f"{where} must be a real number; got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{where} must be finite; got {value!r}")
    return value


def _value(where, value):
    """A number, or an array of finite numbers (as float)."""
    if isinstance(value, (numbers.Real, np.generic)) and not isinstance(
            value, (bool, np.bool_)):
        return _number(where, value)
    if isinstance(value, (str, bytes, Mapping)) or callable(value) or \
            isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{where} must be a number or a sequence of "
                        f"numbers; got {value!r} (for a time-varying rho or "
                        f"f0 use rho_amp, rho_freq, ...; for another fault "
                        f"give a block as 'fault')")
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"{where} must be a number or a sequence of "
                        f"numbers; got {value!r}") from None
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{where} must be finite; got {value!r}")
    return array


def _fault(where, value, target, blocks):
    """The structure a scenario's 'fault' entry asks for, and params."""
    if target.case is None:
        raise ValueError(f"{where}: 'fault' needs a PaperCase to rebuild "
                         f"the loop around; got a ClosedLoop (build one loop "
                         f"per fault and sweep each)")
    if isinstance(value, (bool, np.bool_)):
        if value:
            return ('kind', 'actuator_fault'), {}, 'actuator_fault'
        none = dict(rho=1.0, rho_amp=0.0, f0=0.0, f0_amp=0.0)
        return ('kind', 'actuator_fault'), none, 'none'
    if isinstance(value, str):
        if value not in KINDS:
            raise ValueError(f"{where}: fault must be a kind of "
                             f"{list(KINDS)}, a bool or a fault block; got "
                             f"{value!r}")
        return ('kind', value), {}, value
    if isinstance(value, control.NonlinearIOSystem):
        if 'v' not in value.output_labels or value.ninputs != 1:
            raise ValueError(f"{where}: a fault block needs one input and "
                             f"the output 'v'; '{value.name}' has inputs "
                             f"{value.input_labels}, outputs "
                             f"{value.output_labels}")
        for j, known in enumerate(blocks):
            if known is value:
                break
        else:
            j = len(blocks)
            blocks.append(value)
        return ('block', j), {}, value.name
    raise TypeError(f"{where}: fault must be a kind name, a bool or a "
                    f"fault block; got {value!r}")


def _columns(scenario, label):
    """The table's view of a scenario: flat scalar columns."""
    cols = {}
    for key, value in scenario.items():
        if key == 'params':
            for k, v in value.items():
                cols.update(_flat(k, v))
        elif key == 'fault':
            cols['fault'] = label
        else:
            cols.update(_flat(key, value))
    return cols


def _flat(key, value):
    if np.ndim(value) == 0:
        value = value.item() if isinstance(value, np.generic) else value
        return {key: value}
    flat = np.asarray(value, dtype=float).ravel()
    return {f'{key}_{k + 1}': float(v) for k, v in enumerate(flat)}


def resolve(target, scenario, k, blocks):
    """Resolve scenario `k` into a job and its table columns.

    Raises ValueError or TypeError naming the scenario and the key: an
    unknown key is refused here, before any run (see `unknown_key`).
    """
    where = f"scenarios[{k}]"
    if not isinstance(scenario, Mapping):
        raise TypeError(f"{where} must be a dict; got {scenario!r}")
    structure, params, initial, t_final, label = None, {}, {}, None, None
    if 'fault' in scenario:
        structure, params, label = _fault(where, scenario['fault'], target,
                                          blocks)
    extra = scenario.get('params', {})
    if not isinstance(extra, Mapping):
        raise TypeError(f"{where}['params'] must be a dict; got {extra!r}")
    clash = sorted(set(extra) & set(scenario))
    if clash:
        raise ValueError(f"{where} sets {clash} both directly and in "
                         f"'params'")
    items = [(key, v, False) for key, v in scenario.items()
             if key not in ('fault', 'params')]
    items += [(key, v, True) for key, v in extra.items()]
    if structure is None and target.case is not None and any(
            key in _FAULT_KEYS and key not in target.params
            for key, _, _ in items):
        # a model constant the case's fault lacks: the paper's model
        structure = ('kind', 'actuator_fault')
    allowed = target.allowed(structure, blocks)
    design, paper = {}, target.case is not None
    for key, value, in_params in items:
        at = f"{where}[{key!r}]"
        if not isinstance(key, str):
            raise TypeError(f"{where}: keys must be str; got {key!r}")
        if key in allowed:
            params[key] = _value(at, value)
        elif in_params:             # 'params' holds parameters only
            unknown_key(where, key, target, structure, blocks, True)
        elif key in DESIGN_KEYS and paper:
            design[key] = value
        elif key == 'x0' and paper:
            x0 = _value(at, value)
            n = target.case.design.n
            if np.ndim(x0) != 1 or len(x0) != n:
                raise ValueError(f"{at} must have {n} entries; got "
                                 f"{value!r}")
            initial.update({f'x{i + 1}': float(x0[i]) for i in range(n)})
        elif key == 't_final' and paper:
            t_final = _horizon(at, value)
        elif key in target.states:
            initial[key] = _value(at, value)
        else:
            unknown_key(where, key, target, structure, blocks, False)
    if design:
        params, initial = _design(where, target, design, params, initial)
    columns = _columns(scenario, label)
    return (k, structure, params, initial, t_final), columns


def _horizon(at, value):
    """A scenario's t_final: positive, with 1.._MAX_POINTS 0.01 s steps."""
    t_final = _number(at, value)
    if t_final <= 0:
        raise ValueError(f"{at} must be positive; got {value!r}")
    steps = round(t_final / _STEP)
    if steps < 1:
        raise ValueError(f"{at} must be at least {_STEP / 2:g} s (one "
                         f"{_STEP:g} s output step); got {value!r}")
    if steps > _MAX_POINTS:
        raise ValueError(f"{at} must be at most {_MAX_POINTS * _STEP:g} s "
                         f"({_MAX_POINTS + 1} output points every {_STEP:g} "
                         f"s); got {value!r}")
    return t_final


def _scenario_keys(target):
    """Scenario keys that are not parameters: options of the sweep."""
    keys = ['fault', 'params']
    if target.case is not None:
        keys += list(DESIGN_KEYS) + ['x0', 't_final']
    return keys


def _system(target, structure, blocks):
    """The closed loop a structure's scenarios run (built for errors)."""
    if structure is None:
        return target.system
    from ..closed_loop import adsc_closed_loop
    from .fault_model import kind_fault
    what, which = structure
    case = target.case
    fault = kind_fault(which, t1=target.t1) if what == 'kind' \
        else blocks[which]
    return adsc_closed_loop(case.plant, fault, case.reference, case.design)


def unknown_key(where, key, target, structure, blocks, in_params):
    """Raise the ValueError of `check_param_keys` for a scenario's key.

    The message names the key and its closest parameters (difflib), then
    the closest other scenario keys ('fault', the paper_case overrides,
    the states) and the fault kind a constant belongs to.
    """
    what = f"{where}['params']" if in_params else where
    try:
        check_param_keys(_system(target, structure, blocks), {key: None},
                         what=what)
        message = f"{what} has unknown key {key!r}; it is not a parameter " \
                  f"of this scenario's loop"
    except ValueError as exc:
        message = str(exc)
    kind = _kind_of(key)
    if kind is not None:
        message += (f". {key!r} is a constant of fault={kind!r}: give "
                    f"'fault': {kind!r} in the scenario")
    if not in_params:
        others = _scenario_keys(target)
        names = others + sorted(target.states)
        close = difflib.get_close_matches(key, names, n=3, cutoff=0.6)
        message += (". Besides parameters a scenario takes its loop's "
                    f"states and {others}")
        if close:
            message += f" (closest: {', '.join(map(repr, close))})"
    raise ValueError(message)


def _kind_of(key):
    for kind in KINDS:
        if key in kind_keys(kind):
            return kind
    return None


def _design(where, target, changes, params, initial):
    base = target.case.design
    if 'c' in changes and np.ndim(changes['c']) == 1 \
            and len(changes['c']) != base.n:
        raise ValueError(f"{where}: c must have {base.n} entries for the "
                         f"order-{base.n} plant; got {changes['c']!r}")
    try:
        new = base.replace(**changes)
    except (TypeError, ValueError) as exc:
        raise type(exc)(f"{where}: {exc}") from None
    if new.n != base.n or new.approximated_steps != base.approximated_steps:
        raise ValueError(f"{where}: {sorted(changes)} must keep the order "
                         f"{base.n} of the design")
    old = base.params
    changed = {key: value for key, value in new.params.items()
               if not np.array_equal(value, old[key])}
    params = {**changed, **params}
    extra = {}
    if 'theta0' in changes:
        extra.update({f'theta{i}': np.asarray(new.theta0[i - 1], dtype=float)
                      for i in new.approximated_steps})
    if 'delta0' in changes:
        extra['delta_hat'] = float(new.delta0)
    return params, {**extra, **initial}
