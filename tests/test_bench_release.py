"""README's Engines and Performance tables are generated from
benchmarks/results/release.json (issue 19), by
``python benchmarks/bench_release.py --render``.

Nothing here times anything: the tables are compared with what the data
file renders, the data file is checked for its provenance, and the
renderer is checked on a small hand-made data set.
"""

import datetime
import importlib.util
import pathlib
import re

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent
SCRIPT = ROOT / "benchmarks" / "bench_release.py"


def _module():
    spec = importlib.util.spec_from_file_location("bench_release", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


bench = _module()


@pytest.fixture(scope="module")
def data():
    return bench.load(bench.RESULTS)


# -- README against the data file ---------------------------------------------

def test_readme_marks_both_tables():
    found = bench.marked(bench.README.read_text(encoding="utf-8"))
    assert set(found) == {"engines", "performance"}


def test_readme_tables_equal_the_data_file(data):
    found = bench.marked(bench.README.read_text(encoding="utf-8"))
    for name, body in bench.render(data).items():
        assert found[name] == body, (
            f"README's {name!r} table is not what "
            f"benchmarks/results/release.json renders: run python "
            f"benchmarks/bench_release.py --render")


def test_check_command_passes():
    assert bench.main(["--check"]) == 0


def test_check_finds_a_typed_number(tmp_path, data, capsys):
    text = bench.README.read_text(encoding="utf-8")
    body = bench.marked(text)["engines"]
    row = next(line for line in body.splitlines() if "| <= 1.25x |" in line)
    typed = re.sub(r"\d+\.\d+x \|", "1.01x |", row)
    assert typed != row
    wrong = tmp_path / "README.md"
    wrong.write_text(text.replace(row, typed), encoding="utf-8")
    assert bench.check(data, wrong) == [
        "README.md: table 'engines' differs from "
        "benchmarks/results/release.json: run python "
        "benchmarks/bench_release.py --render"]
    assert bench.main(["--check", "--readme", str(wrong)]) == 1
    assert bench.main(["--render", "--readme", str(wrong)]) == 0
    assert wrong.read_text(encoding="utf-8") == text
    assert bench.main(["--check", "--readme", str(wrong)]) == 0


def test_check_wants_both_markers(tmp_path, data):
    bare = tmp_path / "README.md"
    bare.write_text("# no tables\n", encoding="utf-8")
    assert len(bench.check(data, bare)) == 2
    with pytest.raises(ValueError, match="marks no table"):
        bench.rewrite("# no tables\n", bench.render(data))


# -- provenance ---------------------------------------------------------------

def test_data_file_has_its_provenance(data):
    assert data["schema"] == bench.SCHEMA
    assert data["command"].startswith("python benchmarks/bench_release.py")
    datetime.datetime.fromisoformat(data["date"])
    machine = data["machine"]
    assert machine["cpu"] and machine["platform"] and machine["python"]
    assert machine["cpu_count"] >= 1
    assert data["sides"]["release"]["commit"] == bench.RELEASE_COMMIT
    assert data["sides"]["release"]["name"] == bench.RELEASE_NAME
    assert "commit" in data["sides"]["current"]
    for side in ("release", "current"):
        assert len(data["sides"][side]["fingerprint"]) == 64
        versions = data["versions"][side]
        for key in ("numpy", "scipy", "numba", "control", "python"):
            assert versions[key], (side, key)
    assert data["tolerance"] == {"rtol": 1e-3, "atol": 1e-6}
    assert len(data["load_start"]) == 3 and len(data["load_end"]) == 3
    assert data["duration_s"] > 0


def test_every_item_has_its_load_and_both_sides(data):
    assert set(bench.ITEMS) <= set(data["items"])
    for key, item in data["items"].items():
        if key == "suite":
            continue
        assert len(item["load"]["before"]) == 3, key
        assert len(item["load"]["after"]) == 3, key
        sides = {"current"} if key == "bench_sweep" else {"release",
                                                         "current"}
        assert sides <= set(item), key


def test_the_release_was_the_release(data):
    """Each child reported the package it imported; the run stops when it
    is not the side's, so the data names the trees measured."""
    assert data["sides"]["release"]["tree"] != data["sides"]["current"][
        "tree"]
    assert data["versions"]["release"]["adsc_control"] == "0.2.0"


# -- the renderer, on a small hand-made data set ------------------------------

SMALL = {
    'schema': 1, 'command': 'python benchmarks/bench_release.py --quick',
    'quick': True, 'date': '2026-01-02T03:04:05+00:00', 'duration_s': 150,
    'machine': {'cpu': 'Test CPU', 'cpu_count': 2, 'platform': 'Linux',
                'python': '3.11.7'},
    'load_start': [0.5, 0.4, 0.3], 'load_end': [1.5, 0.9, 0.5],
    'tolerance': {'rtol': 1e-3, 'atol': 1e-6},
    'plan': {'cold': 1, 'imports': 3, 'first': 3, 'new': 1, 'warm': 1,
             'runs': 5, 'fixed': 30, 'python': 1, 'stock': 1, 'parts': 1,
             'sweep': 1, 'scenarios': 100, 'bench_sweep_repeat': 1},
    'sides': {'release': {'name': '0.2.0', 'tree': '/r', 'commit': 'd0c6b2d',
                          'fingerprint': 'ab' * 32},
              'current': {'tree': '/c', 'commit': '0123456789abcdef',
                          'fingerprint': 'cd' * 32}},
    'versions': {'current': {'numpy': '2.0', 'scipy': '1.1', 'numba': '0.6',
                             'control': '0.10', 'adsc_control': '0.2.0',
                             'python': '3.11.7'}},
    'items': {
        'warm': {
            'load': {'before': [1.0, 1, 1], 'after': [1.2, 1, 1]},
            'release': {'numba_s': 0.02, 'hand_s': 0.01, 'ratio': 2.0,
                        'fixed_s': 0.0015, 'hand_fixed_s': 0.0005,
                        'fixed_extra_s': 0.001, 'python_s': 1.5,
                        'python_ratio': 75.0, 'same_s': 0.02,
                        'other_s': 0.021, 'params_ratio': 1.05,
                        'stock_s': 4.0, 'hand_numpy_s': 0.5,
                        'evaluations': {'numba': 8000, 'hand': 8000,
                                        'python': 8000, 'stock': 8000,
                                        'hand_numpy': 8000}},
            'current': {'numba_s': 0.012, 'hand_s': 0.01, 'ratio': 1.2,
                        'fixed_s': 0.0007, 'hand_fixed_s': 0.0005,
                        'fixed_extra_s': 0.0002, 'python_s': 1.2,
                        'python_ratio': 100.0, 'same_s': 0.012,
                        'other_s': 0.012, 'params_ratio': 1.0,
                        'hand_numpy_s': 0.5,
                        'evaluations': {'numba': 8000, 'hand': 8000,
                                        'python': 8000,
                                        'hand_numpy': 8000}}},
        'import': {'load': {'before': [0.8, 1, 1], 'after': [0.9, 1, 1]},
                   'release': {'error': 'ChildError: boom'},
                   'current': {'extra': 0.15, 'adsc_control': 0.65,
                               'control': 0.5}},
        'cold': {'load': {'before': [1.1, 1, 1], 'after': [1.3, 1, 1]},
                 'release': {'seconds': 12.5},
                 'current': {'seconds': 11.0}},
    },
}

ENGINES = """\
| figure | target | release 0.2.0 | this version | met? |
|---|---|---|---|---|
| `engine='numba'`, warm, against the hand-fused numba loop (`benchmarks/handfused_numba_case1.py`) in the same process | <= 1.25x | 20.0 ms / 10.0 ms: 2.00x | 12.0 ms / 10.0 ms: 1.20x | yes |
| one right-hand-side evaluation against the hand-fused one (`bench_engines.py` 1b) | <= 1.2x | not measured | not measured |  |
| the 24 outputs at the 2001 output times, share of a warm run (1c) | <= 10 % | not measured | not measured |  |
| fixed cost per call: a 6-point 0.05 s run over the hand-fused loop's (1d) | <= +0.3 ms | 1.50 ms against 500 µs: +1.00 ms | 700 µs against 500 µs: +200 µs | yes |
| `engine='python'` / `engine='numba'`, warm | >= 50x | 1.50 s / 20.0 ms: 75x | 1.20 s / 12.0 ms: 100x | yes |
| cold first call, empty caches: after the import to the first result, fresh process | <= 10 s | 12.5 s | 11.0 s | **no** |
| a new diagram of known block kinds (Case 1 with `dead_zone`), fresh process | <= 2.5 s | not measured | not measured |  |
| fresh process, disk cache warm: after the import to the first result | <= 0.3 s | not measured | not measured |  |
| `import adsc_control` over `import control`, fresh interpreters (the median of paired differences; the medians) | <= +0.2 s | failed (see `release.json`) | +150 ms (650 ms against 500 ms) | yes |
| a call with other `params` against one with the same | <= 1.5x | 21.0 ms / 20.0 ms: 1.05x | 12.0 ms / 12.0 ms: 1.00x | yes |
| peak memory of a 500 s run (50 001 output times), above the import baseline | <= 2x its result arrays | not measured | not measured |  |
| a large fuzzy grid, n = 6, m = 5 (19 530 rules), one evaluation | <= 2 ns per rule | not measured | not measured |  |
| sweep of 100 random fault scenarios, `executor=2`, `tolerance='scipy'` (0.2.0: no such keyword, the same tolerances), fresh process: scenarios per CPU-second | >= 80 | not measured | not measured |  |
| the same sweep's wall time | <= 0.7 s (7 s per 1000) | not measured | not measured |  |
| sweep CPU / a plain `simulate` loop's (`bench_sweep.py` item 1, 100 scenarios) | <= 1.05x | not measured: 0.2.0's `sweep` has no `tolerance` keyword, which the benchmark needs | not measured |  |

Generated by `python benchmarks/bench_release.py --quick` into `benchmarks/results/release.json` on 2026-01-02 (a 2 min run): Test CPU, 2 CPUs shared with other jobs, 1-minute load average 0.5 to 1.5 (each item's before and after are in the file). Release 0.2.0 (d0c6b2d) and this version (0123456 and the working tree, package sha256 cdcdcdcd) run back to back, alternately, each only in fresh processes with its own caches. Case 1, 0..20 s, 2001 output times, rtol 1e-3, atol 1e-6; medians of 1 process(es) per version of 5 warm runs and 30 short runs each; of 1 cold, 1 new-diagram, 3 warm-cache and 3 import processes; of 1 sweep(s) of 100 scenarios. numpy 2.0, scipy 1.1, python-control 0.10, numba 0.6, Python 3.11.7.
"""

PERFORMANCE = """\
| way of simulating Case 1 | release 0.2.0 | this version | this / release |
|---|---|---|---|
| `paper_case(1)` on `engine='python'` (one pass per evaluation) | 1.50 s, 8 000 evaluations, 188 µs each | 1.20 s, 8 000 evaluations, 150 µs each | 0.80x |
| the same blocks through python-control's stock `interconnect` loop (`fast=False`) | 4.00 s, 8 000 evaluations, 500 µs each | not measured |  |
| hand-fused numpy RHS straight into `solve_ivp` (`benchmarks/handfused_case1.py`, no adsc_control code: a yardstick) | 500 ms, 8 000 evaluations, 62.5 µs each | 500 ms, 8 000 evaluations, 62.5 µs each | 1.00x |
| `engine='numba'`, warm (see Engines) | 20.0 ms, 8 000 evaluations, 2.50 µs each | 12.0 ms, 8 000 evaluations, 1.50 µs each | 0.60x |
| hand-fused numba loop (`benchmarks/handfused_numba_case1.py`, on the version's compiled solver: a yardstick) | 10.0 ms, 8 000 evaluations, 1.25 µs each | 10.0 ms, 8 000 evaluations, 1.25 µs each | 1.00x |

Measured with the Engines table by `python benchmarks/bench_release.py --quick` into `benchmarks/results/release.json` on 2026-01-02 (a 2 min run): Test CPU, 2 CPUs shared with other jobs, 1-minute load average 0.5 to 1.5 (each item's before and after are in the file): medians of 1 process(es) per version, each of 5 numba and hand-fused numba runs, 1 python-engine and hand-fused numpy run(s) and 1 stock-loop run(s), after a warm-up; rtol 1e-3, atol 1e-6. This / release: the ratio of the wall times.
"""


def test_render_engines_of_a_small_data_set():
    assert bench.render(SMALL)["engines"] == ENGINES


def test_render_performance_of_a_small_data_set():
    assert bench.render(SMALL)["performance"] == PERFORMANCE


def test_a_figure_not_met_is_marked():
    row = next(line for line in ENGINES.splitlines()
               if line.startswith("| cold first call"))
    assert row.endswith("| 12.5 s | 11.0 s | **no** |")


@pytest.mark.parametrize("value, text", [
    (2.0, "2.00 s"), (0.0123, "12.3 ms"), (0.00045, "450 µs"),
    (1.23456e-6, "1.23 µs"), (123.4, "123 s"), (None, "n/a")])
def test_durations(value, text):
    assert bench._time(value) == text


def test_numbers():
    assert bench._signed(-0.0004) == "-400 µs"
    assert bench._signed(0.15) == "+150 ms"
    assert bench._e(1e-3) == "1e-3" and bench._e(1e-6) == "1e-6"
    assert bench._int(50001) == "50 001"
    assert bench._num(0.0897) == "0.0897"
    assert bench._x(1.254) == "1.25x"


def test_a_tree_that_changed_during_the_run_is_said():
    import copy
    data = copy.deepcopy(SMALL)
    data['sides']['current']['fingerprint_end'] = 'ef' * 32
    note = bench.render(data)['engines'].splitlines()[-1]
    assert ("(0123456 and the working tree, package sha256 cdcdcdcd, which "
            "changed during the run: sha256 efefefef at its end) run back "
            "to back") in note
    data['sides']['current']['fingerprint_end'] = 'cd' * 32
    assert bench.render(data) == bench.render(SMALL)
