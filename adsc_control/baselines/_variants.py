"""The paper's law with one ingredient changed: now options of the design.

The variants (δ̂ held, δ̂ projected, saturation-aware) are options of
`adsc_control.adsc_design` (``adaptation='held'``, ``delta_bounds``,
``u_limits``), built by `adsc_control.adsc_controller` with its own
callbacks and kernel: the law has one home, `adsc_control.controller`.
`variant_controller` maps the old arguments onto those options, and
`deprecated` is how the old factories say so.
"""

import warnings

from ..exceptions import AdscDeprecationWarning
from ..controller import GAIN_MODES, adsc_controller, project_interval
from ._common import require_design

__all__ = ['variant_controller', 'DELTA_MODES', 'deprecated',
           'project_interval']

#: How a variant treats δ̂.
DELTA_MODES = ('adaptive', 'held', 'projected')
assert set(DELTA_MODES) <= set(GAIN_MODES)


def deprecated(old, new):
    """Warn that the factory `old` is deprecated in favour of `new`.

    An `AdscDeprecationWarning` (a `DeprecationWarning`) pointing at the
    caller's line (the old
    factories stay for one release).
    """
    warnings.warn(f"{old} is deprecated and will be removed in the next "
                  f"release; use {new} (the same block, the same "
                  f"trajectories)", AdscDeprecationWarning, stacklevel=3)


def variant_controller(design, *, delta='adaptive', saturation=False,
                       params=None, **kwargs):
    """The paper's law with δ̂ held or projected, or saturation-aware.

    The same block as `adsc_controller` of the design with the matching
    options.

    Parameters
    ----------
    design : ADSCDesign
    delta : {'adaptive', 'held', 'projected'}
        The δ̂ law: (43), none (δ̂ = ``delta0``) or (43) projected onto
        [``delta_min``, ``delta_max``] (boundary layer ``proj_eps``).
    saturation : bool
        Clip u to [``u_min``, ``u_max``] from ``t_limits`` on, and add the
        auxiliary system.
    params : dict
        The variant's values under those keys.
    **kwargs
        `name` and other keywords of `control.NonlinearIOSystem`.
    """
    design = require_design(design)
    if delta not in DELTA_MODES:
        raise ValueError(f"delta must be one of {list(DELTA_MODES)}; got "
                         f"{delta!r}")
    p = dict(params or {})
    changes = {}
    if delta == 'held':
        changes.update(adaptation='held',
                       delta0=p.get('delta0', design.delta0))
    elif delta == 'projected':
        changes.update(delta_bounds=(p['delta_min'], p['delta_max']),
                       proj_eps=p.get('proj_eps', design.proj_eps))
    if saturation:
        changes.update(u_limits=(p['u_min'], p['u_max']),
                       t_limits=p.get('t_limits', 0.0))
    return adsc_controller(design.replace(**changes) if changes else design,
                           **kwargs)
