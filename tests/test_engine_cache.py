"""The numba engine's disk cache, damaged or unusable, is worked around.

Every test points ``ADSC_CONTROL_CACHE`` to its own ``tmp_path`` and
starts from a process state that has loaded no program (the tables of
loaded programs, and of compiled kernels where it matters, emptied), so
that each load reads the disk as a new process would; the user's real
cache is never touched.
"""

import glob
import importlib.util
import math
import os
import re
import subprocess
import sys
import textwrap
import warnings
import weakref

import numpy as np
import pytest

import control

import adsc_control as ac

pytest.importorskip('numba')

from adsc_control.engines import cache, compiler                # noqa: E402
from adsc_control.engines.cache import CacheWarning, cache_dir  # noqa: E402

T = np.linspace(0.0, 1.0, 11)


def _decay(t, x, u, params):
    return np.array([-2.0 * x[0]])


def decay_block():
    """x' = -2 x: x(t) = e^(-2t)."""
    return control.nlsys(_decay, None, inputs=0, states=1, outputs=1,
                         name='decay')


def run():
    return ac.simulate(decay_block(), T, [1.0], engine='numba',
                       solve_ivp_kwargs={'rtol': 1e-8, 'atol': 1e-10})


def check(resp):
    assert resp.success
    np.testing.assert_allclose(resp.outputs[0], np.exp(-2.0 * T),
                               rtol=1e-6)


def forget(monkeypatch, kernels=False):
    """As a new process: no program loaded (nor kernel compiled)."""
    monkeypatch.setattr(compiler, '_PROGRAMS', {})
    monkeypatch.setattr(compiler, '_BY_SYSTEM', weakref.WeakKeyDictionary())
    if kernels:
        monkeypatch.setattr(compiler, '_JITTED', {})


@pytest.fixture
def where(monkeypatch, tmp_path):
    """An empty cache directory of the test's own."""
    monkeypatch.setenv('ADSC_CONTROL_CACHE', str(tmp_path / 'cache'))
    monkeypatch.setattr(cache, '_FALLBACK', {})
    forget(monkeypatch)
    return str(tmp_path / 'cache' / 'numba')


def cache_warnings(record):
    return [w for w in record if issubclass(w.category, CacheWarning)]


def no_cache_warning(monkeypatch):
    """A run from the cache as it is now: it must load without a word."""
    forget(monkeypatch)
    with warnings.catch_warnings():
        warnings.simplefilter('error', CacheWarning)
        check(run())


def test_a_healthy_cache_says_nothing(where, monkeypatch):
    check(run())
    assert glob.glob(os.path.join(where, 'adsc_*.py'))
    no_cache_warning(monkeypatch)


@pytest.mark.parametrize('damage', ['not utf-8', 'other text'])
def test_damaged_source_is_replaced(where, monkeypatch, damage):
    check(run())
    [path] = glob.glob(os.path.join(where, 'adsc_*.py'))
    with open(path, encoding='utf-8') as f:
        source = f.read()
    with open(path, 'wb') as f:
        f.write(b'\xff\xfe' + os.urandom(512) if damage == 'not utf-8'
                else b'x = 1\n')
    forget(monkeypatch)
    with pytest.warns(CacheWarning) as record:
        check(run())
    [warning] = cache_warnings(record)
    assert re.search(r"cache entry adsc_\w+\.py in .* was damaged",
                     str(warning.message))
    assert where in str(warning.message)
    with open(path, encoding='utf-8') as f:
        assert f.read() == source
    no_cache_warning(monkeypatch)


@pytest.mark.parametrize('files', [('evaluate', 'nbi'), ('evaluate', 'nbc')])
@pytest.mark.parametrize('how', ['truncated', 'empty'])
def test_damaged_numba_files_are_discarded(where, monkeypatch, files, how):
    check(run())
    damaged = []
    for name, ext in zip(files[::2], files[1::2]):
        [path] = glob.glob(os.path.join(where, '__pycache__',
                                        f'adsc_*.{name}-*.{ext}'))
        size = os.path.getsize(path)
        with open(path, 'r+b') as f:
            f.truncate(size // 2 if how == 'truncated' else 0)
        damaged.append(path)
    forget(monkeypatch)
    with pytest.warns(CacheWarning) as record:
        check(run())
    found = cache_warnings(record)
    assert len(found) == len(damaged)       # one for each entry
    for warning, path in zip(found, damaged):
        text = str(warning.message)
        index = os.path.basename(path).split('.py')[0]
        assert f"cache entry {index}" in text and "failed to load" in text
        assert os.path.join(where, '__pycache__') in text
    no_cache_warning(monkeypatch)


def test_a_directory_below_a_file_falls_back(where, monkeypatch, tmp_path):
    # a path below a regular file cannot be created, even by root (which
    # writes to read-only directories: see the test after this one)
    blocker = tmp_path / 'a_file'
    blocker.write_text('not a directory')
    monkeypatch.setenv('ADSC_CONTROL_CACHE', str(blocker / 'below'))
    configured = cache_dir()
    with pytest.warns(CacheWarning) as record:
        check(run())
    [warning] = cache_warnings(record)
    private = cache_dir()
    assert private != configured and os.path.isdir(private)
    assert not private.startswith(str(tmp_path))
    text = str(warning.message)
    assert configured in text and private in text and "unusable" in text
    assert glob.glob(os.path.join(private, 'adsc_*.py'))
    # the process keeps to it, without another word
    no_cache_warning(monkeypatch)
    assert cache_dir() == private


@pytest.mark.skipif(not hasattr(os, 'geteuid') or os.geteuid() == 0,
                    reason="root ignores the mode of a directory; the "
                           "path below a file stands for a read-only one")
def test_a_read_only_directory_falls_back(where, monkeypatch):
    os.makedirs(where)
    os.chmod(where, 0o555)
    try:
        with pytest.warns(CacheWarning, match=re.escape(where)):
            check(run())
        assert cache_dir() != where
    finally:
        os.chmod(where, 0o755)


KERNEL_MODULE = '''
import numpy as np
from adsc_control.blocks import Block, Kernel

def _out(t, x, u, p, c, w, y):
    y[0] = x[0]

def _upd(t, x, u, p, c, w, dx):
    dx[0] = -p[0] * x[0]

def _update(t, x, u, params):
    return -params['k'] * x

def block(name):
    return Block(_update, None, feedthrough=False, inputs=0, states=1,
                 outputs=['y'], params={'k': 3.0}, name=name,
                 kernel=Kernel(_out, _upd, lambda params: [params['k']]))
'''


def test_damaged_kernel_cache_is_discarded(where, monkeypatch, tmp_path):
    # a kernel of the user's own, cached by numba beside its module
    folder = tmp_path / 'kernels'
    folder.mkdir()
    (folder / 'my_kernels.py').write_text(textwrap.dedent(KERNEL_MODULE))
    spec = importlib.util.spec_from_file_location(
        'my_kernels', folder / 'my_kernels.py')
    module = importlib.util.module_from_spec(spec)
    monkeypatch.setitem(sys.modules, 'my_kernels', module)
    spec.loader.exec_module(module)

    def kernel_run(name):
        resp = ac.simulate(module.block(name), T, [1.0], engine='numba',
                           solve_ivp_kwargs={'rtol': 1e-8, 'atol': 1e-10})
        np.testing.assert_allclose(resp.outputs[0], np.exp(-3.0 * T),
                                   rtol=1e-6)

    forget(monkeypatch, kernels=True)
    kernel_run('first')
    [index] = glob.glob(str(folder / '__pycache__' / 'my_kernels._upd-*.nbi'))
    with open(index, 'r+b') as f:
        f.truncate(os.path.getsize(index) // 2)
    # another diagram (glue compiled anew) in a "new process"
    forget(monkeypatch, kernels=True)
    with pytest.warns(CacheWarning) as record:
        kernel_run('second')
    [warning] = cache_warnings(record)
    assert str(folder / '__pycache__') in str(warning.message)
    assert 'my_kernels._upd' in str(warning.message)


def test_other_errors_pass_through_recovering():
    def broken():
        raise ZeroDivisionError("not the cache's")

    with warnings.catch_warnings():
        warnings.simplefilter('error', CacheWarning)
        with pytest.raises(ZeroDivisionError, match="not the cache's"):
            cache.recovering(broken)
    assert cache.recovering(lambda: math.pi) == math.pi


# -- the user's functions of this package's own modules ----------------------

def _defined_as_ours(calls):
    """g(t, x) = calls(t, x), as if defined in adsc_control.plants."""
    scope = {'calls': calls}
    exec("def g(t, x):\n    return calls(t, x)\n", scope)
    scope['g'].__module__ = 'adsc_control.plants'
    return scope['g']


def _closure(k):
    return lambda t, x: k * x[0]


@pytest.mark.parametrize('fn, cached', [
    (ac.plants._case1_f1, True),                      # a paper plant's
    (_defined_as_ours(ac.plants._case1_f2), True),    # calling ours
    (lambda t, x: x[0], False),                       # the user's
    (_closure(2.0), False),                           # a closure
    (_defined_as_ours(lambda t, x: x[0]), False),     # calling the user's
])
def test_only_our_own_functions_are_cached_alone(fn, cached):
    """numba's cache knows a function by its bytecode and file stamp, not
    by its globals: a user's function (which a notebook may redefine)
    is never cached alone."""
    assert compiler.ours(fn) is cached


CHECKED = textwrap.dedent("""
    import numpy as np
    from adsc_control import plants
    from adsc_control.engines import compiler
    f2 = plants._case1_f2
    f = compiler._jit(f2, compiler.ours(f2), check=True)
    try:
        f(0.0, np.array([1.0]))                  # reads x[1]
        print('no-error', end=' ')
    except IndexError:
        print('IndexError', end=' ')
    print(f.py_func.__qualname__, sum(f.stats.cache_hits.values()))
""")


def test_our_cached_functions_keep_their_bounds_checks(tmp_path):
    """Cached under a name of their own, checked: loaded from the disk
    cache in a second process, an index past the array still raises."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path))
    runs = [subprocess.run([sys.executable, '-c', CHECKED], check=True,
                           capture_output=True, text=True, env=env)
            .stdout.split() for _ in range(2)]
    assert runs[0] == ['IndexError', '_case1_f2__checked', '0']
    assert runs[1] == ['IndexError', '_case1_f2__checked', '1']
