"""The explorer's status line: the note on the values, why the run
stopped, the figures of merit and where they come from, the engine."""

from ..cases import TOLERANCES
from .runs import TOLERANCE


def _escape(text):
    """`text` safe in HTML.

    Examples
    --------
    >>> _escape('t2 <= t1 & more')
    't2 &lt;= t1 &amp; more'
    """
    return (str(text).replace('&', '&amp;').replace('<', '&lt;')
            .replace('>', '&gt;'))


def _provenance(metrics):
    """Where the figures of `metrics` come from, in a sentence."""
    tol = ', '.join(f'{k} {v:g}' for k, v in TOLERANCES[TOLERANCE].items())
    if metrics.get('steps'):
        return (f"figures from {metrics['points']} points (the output points "
                f"and the solver's accepted steps) at {tol}")
    return (f"figures from the {metrics['points']} output points only (the "
            f"engine kept no steps): they depend on the output step")


def _stopped_html(message, response):
    """Why the run stopped early or was rejected, and how far it got."""
    reached = '' if response is None or not response.time.size else (
        f" The plots show the run up to t = {response.time[-1]:.3g} s.")
    return (f'<p style="color:#b00020"><b>Stopped.</b> '
            f'{_escape(message)}.{reached}</p>')


def _metrics_html(m, engine):
    """The figures of merit `m` of a run on `engine`: a table of the
    windows, then peak |u|, the range of δ̂ and the evaluations."""
    rows = ''.join(
        f"<tr><td>[{w['window'][0]:g}, {w['window'][1]:.3g}]</td>"
        f"<td>{w['max_abs_e']:.4g}</td><td>{w['rms_e']:.4g}</td></tr>"
        for w in m['windows'])
    lo, hi = m['delta_hat_range']
    return ('<table><tr><th>window (s)</th><th>max|e|</th>'
            f'<th>RMS e</th></tr>{rows}</table>'
            f"<p>peak |u| {m['peak_abs_u']:.5g}; δ̂ in [{lo:.3g}, "
            f"{hi:.3g}]; {m['rhs_evaluations']} right-hand-side "
            f"evaluations; engine {engine}</p>"
            f"<p><small>{_escape(_provenance(m))}</small></p>")


def _status_html(notice, message, response, metrics, engine, engine_note):
    """The status line: the note on the values, why the run stopped, the
    figures of merit and where they come from, the engine."""
    parts = []
    if notice:
        parts.append(f'<p style="color:#8a4b00"><b>Note.</b> '
                     f'{_escape(notice)}.</p>')
    if message is not None:
        parts.append(_stopped_html(message, response))
    if metrics is not None:
        parts.append(_metrics_html(metrics, engine))
    if engine_note:
        parts.append(f'<p><i>{_escape(engine_note)}</i></p>')
    return ''.join(parts)
