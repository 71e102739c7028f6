"""Fidelity of the three cases' headline numbers, without drift.

The figures of merit of each case (max|e| and RMS e per window, peak |u|,
∫u² dt, the δ̂ range, the time reached) are computed at rtol 1e-10 on the
numba engine, whose steps are its own (scipy's RK45, compiled) and not
those of the installed scipy release, and compared with the values stored
in ``tests/data/fidelity.json`` with the tolerance and versions that
produced them. A change beyond 1e-6 relative fails, naming both.

If a change is intended (a new figure definition, a fixed bug), regenerate
the stored values and commit them with the change::

    python tests/test_fidelity.py --regenerate
"""

import datetime
import json
import math
import pathlib
import sys

import pytest

#: CI runs these again against the newest release of every dependency.
pytestmark = pytest.mark.drift

STORE = pathlib.Path(__file__).parent / 'data' / 'fidelity.json'
#: The tolerance of the stored runs: converged far beyond the figures'
#: own precision (every figure moves by less than 1e-7 from 1e-9 to 1e-10).
RTOL, ATOL = 1e-10, 1e-13
ENGINE = 'numba'
#: Largest relative change that passes.
REL_TOL = 1e-6
#: Below this, a difference passes whatever the relative change (a figure
#: that is exactly 0, or a δ̂ bound held at δ̂(0)).
ABS_FLOOR = 1e-12
#: Each case's windows: the defaults of `case_metrics` and README's.
WINDOWS = {1: [(0, 1), (1, 5), (5, 10), (10, 20), (2, 20)],
           2: [(0, 1), (1, 5), (5, 10), (10, 20), (2, 20)],
           3: [(0, 1), (1, 5), (5, 10), (10, 30)]}


def versions():
    from adsc_control.report import versions
    return versions()


def measure(number):
    """The figures of case `number` at the stored tolerance."""
    from adsc_control.convergence import figures_of_merit
    run = figures_of_merit(number, rtol=RTOL, atol=ATOL, engine=ENGINE,
                           windows=WINDOWS[number])
    assert run['success'], run['message']
    return run


def regenerate(path=STORE):
    """Compute every case and write the stored values."""
    cases = {}
    for number in sorted(WINDOWS):
        run = measure(number)
        cases[str(number)] = dict(figures=run['figures'],
                                  rhs_evaluations=run['rhs_evaluations'])
    data = dict(
        generated_by="python tests/test_fidelity.py --regenerate",
        date=datetime.date.today().isoformat(), rtol=RTOL, atol=ATOL,
        engine=ENGINE, step=0.01, versions=versions(),
        windows={str(k): [list(w) for w in v] for k, v in WINDOWS.items()},
        cases=cases)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=1) + "\n")
    return data


def _stored():
    if not STORE.exists():
        pytest.fail(f"no stored values at {STORE}: run python "
                    f"tests/test_fidelity.py --regenerate")
    return json.loads(STORE.read_text())


def _show(v):
    return ", ".join(f"{k} {v[k]}" for k in sorted(v) if v[k] is not None)


def test_store_names_its_provenance():
    data = _stored()
    assert data['rtol'] == RTOL and data['atol'] == ATOL
    assert data['engine'] == ENGINE
    for key in ('numpy', 'scipy', 'control', 'numba', 'python'):
        assert data['versions'][key], key
    assert sorted(data['cases']) == ['1', '2', '3']
    for number, case in data['cases'].items():
        figures = case['figures']
        assert 'peak_abs_u' in figures and 'delta_hat_min' in figures
        a, b = WINDOWS[int(number)][-1]
        assert f"max_abs_e[{a:g},{b:g}]" in figures


@pytest.mark.parametrize("number", [1, 2, 3])
def test_headline_numbers_have_not_moved(number):
    data = _stored()
    stored = data['cases'][str(number)]['figures']
    now = measure(number)['figures']
    here = versions()
    moved = []
    for name, old in stored.items():
        new = now.get(name)
        if new is None:
            moved.append(f"{name}: stored {old!r}, now missing")
            continue
        if old is None or not math.isfinite(new):
            if old != new and not (old is None and not math.isfinite(new)):
                moved.append(f"{name}: stored {old!r}, now {new!r}")
            continue
        change = abs(new - old)
        if change > max(REL_TOL * abs(old), ABS_FLOOR):
            rel = change / abs(old) if old else math.inf
            moved.append(f"{name}: stored {old!r}, now {new!r} (relative "
                         f"change {rel:.2e})")
    assert not moved, (
        f"case {number} at rtol {RTOL:g}, atol {ATOL:g} on the {ENGINE} "
        f"engine moved by more than {REL_TOL:g} relative:\n  "
        + "\n  ".join(moved)
        + f"\nstored with {_show(data['versions'])} on {data['date']};"
        f"\nnow with {_show(here)}."
        f"\nIf the change is intended, run python tests/test_fidelity.py "
        f"--regenerate and commit tests/data/fidelity.json with it.")


if __name__ == '__main__':
    if sys.argv[1:] != ['--regenerate']:
        sys.exit("usage: python tests/test_fidelity.py --regenerate")
    out = regenerate()
    print(f"wrote {STORE} ({_show(out['versions'])})")
