"""An interactive explorer of a paper case, for Jupyter.

``explore(case=1)`` returns an ipywidgets app: sliders for the design
parameters c_i, τ_i, ϑ, μ, π, Φ_i and η_i, a drop-down of fault blocks
with sliders for that fault's own parameters, the fault onset t1 and the
horizon; four plots (y and y_d, the tracking error e, the control u, and
δ̂ against δ = 1/ρ), the figures of merit of `adsc_control.metrics`, the
block diagram of the current loop and, given the table of
`adsc_control.tune` (``front=``), its Pareto front with the current
run's point.

A slider change never rebuilds the diagram: every slider is a
python-control parameter of the closed loop under the paper's name
(``c1``, ``tau3``, ``vartheta``, ``t1``, ``rho``, ...), so a change is
one more `simulate` call with other ``params``, on the compiled engine
(``engine='numba'``) where it works and on the python engine where it
does not. Only a change of the fault type rebuilds the loop, with
`adsc_closed_loop`.

Every run is at the tolerances `PaperCase.simulate` defaults to
(`TOLERANCE`) and keeps the solver's accepted steps, so the figures of
merit it shows (`case_metrics`) are converged and do not depend on the
output step of the plots.

A run that diverges or chatters stops early (`simulate` with
``ignore_errors=True`` and a budget of evaluations): the plots show the
run up to the stop and the status line says what happened and when. A
combination that the blocks reject (t2 <= t1) shows the blocks' message.
A value outside a slider's range is clamped with a note saying so, and
a NaN is refused with a note (no run); a misspelt key in ``params`` is a
ValueError naming the closest keys.

ipywidgets is imported only when an explorer is built (it is not a
dependency of the package). Everything the app shows is also reachable
from Python, for scripts and tests::

    app = explore(1)
    ex = app.explorer                 # the Explorer behind the widgets
    ex.controls['tau3'].value = 0.04  # redraws, like a slider drag
    ex.set(c1=5.0, vartheta=0.2)      # several at once, one redraw
    ex.response, ex.message, ex.metrics, ex.figure

The package's modules, one part each: `adsc_control.explore.options` (the
fault drop-down and the slider ranges), `adsc_control.explore.runs` (a
converged run of the current loop and its figures of merit),
`adsc_control.explore.explorer` (the `Explorer`, which wires the controls,
the runs, the figure and the status line). Its private parts: the panel
of controls (``_controls``, ``_sliders``), the figure (``_plots``,
``_texts``), the status line (``_status``), the loop's diagram and the
front of `tune` (``_side``) and when to rerun (``_schedule``). Import
the names from here or from their module by name
(``from adsc_control.explore.runs import MAX_EVALUATIONS``): the attribute
``adsc_control.explore`` is the function `explore`, not this package.

Examples
--------
>>> DEFAULT_FAULTS[:3]
('paper', 'constant', 'healthy')
>>> slider_range('tau3', 0.02)
(0.001, 0.1, True)
"""

from .explorer import Explorer
from .options import DEFAULT_FAULTS, FAULT_LABELS, slider_range
from .runs import MAX_EVALUATIONS, TOLERANCE, available_engine

__all__ = ['explore', 'Explorer', 'FAULT_LABELS', 'DEFAULT_FAULTS',
           'MAX_EVALUATIONS', 'TOLERANCE', 'slider_range',
           'available_engine']


def explore(case=1, *, engine='auto', step=0.02, params=None, front=None):
    """An ipywidgets app to explore a case of Section 5.

    Sliders set the design parameters c_i, τ_i, ϑ, μ, π, Φ_i, η_i (the
    python-control ``params`` of the closed loop, under the paper's
    names), a drop-down picks the fault block (`FAULT_LABELS`) and shows
    sliders for its own constants, and two sliders set the fault onset
    t1 and the horizon. Each change reruns the loop with the new
    ``params`` (no rebuild; a fault change rebuilds the loop) and redraws
    y and y_d, e, u, and δ̂ against δ = 1/ρ, with the figures of merit of
    the run. A run that diverges shows its message instead.

    Parameters
    ----------
    case : int or PaperCase, optional
        1, 2 or 3 (`paper_case`), or a built case (default 1).
    engine : {'auto', 'numba', 'python'}, optional
        'auto': the compiled engine where it works, else python.
    step : float, optional
        Output step of the plots, s (default 0.02); the figures of merit
        do not depend on it (they include the solver's accepted steps).
    params : dict, optional
        Starting values by the paper's names, e.g. ``{'tau3': 0.04}``
        (see `Explorer`).
    front : pandas.DataFrame, optional
        The table of `adsc_control.tune` for the case: its trials and
        Pareto front (Note 7) are drawn under the plots with the current
        run's point, max|e| on ``front.attrs['window']`` against ∫u² dt
        (see `Explorer`).

    Returns
    -------
    ipywidgets.HBox
        Display it in Jupyter; ``app.explorer`` is the `Explorer`.

    Raises
    ------
    ValueError
        If `params` has a key that no block of the case's loop reads,
        naming the closest keys (`adsc_control.check_param_keys`), or
        `front` lacks a column or the ``attrs['window']`` of a `tune`
        table.
    TypeError
        If `front` is not a pandas DataFrame.

    Examples
    --------
    >>> app = explore(1)
    >>> ex = app.explorer
    >>> ex.controls['tau3'].value = 0.04      # redraws with the new run
    >>> ex.params()['tau3'], ex.message is None, ex.loop is ex.case.closed_loop
    (0.04, True, True)
    """
    return Explorer(case, engine=engine, step=step, params=params,
                    front=front).app
