"""The engine's disk cache: where, under what name, and how.

A generated module (`adsc_control.engines.codegen`) is named by
`fingerprint`, a hash of everything that shapes its code: the source
(the wiring), and each function it calls by its code object (bytecode,
constants, names), defaults, closure values and the values of the
globals it reads, recursively; never an object's address, never a
parameter value (those are data). numba keeps the compiled code beside
the file, in ``__pycache__``; a file is never rewritten, since numba's
cache checks its time stamp.

A damaged entry (a file that is not what its name says, an index or data
file of numba's that does not load) is discarded and compiled again, and
a directory that cannot be written is replaced by a private temporary
one for the process; each with a `CacheWarning`.
"""

import atexit
import functools
import glob
import hashlib
import os
import shutil
import tempfile
import threading
import types
import warnings

import numpy as np

from .._validate import Constant
from ..exceptions import CacheWarning
from .codegen import VERSION

__all__ = ['cache_dir', 'fingerprint', 'write_once', 'store', 'recovering',
           'CacheWarning']




def _configured():
    root = os.environ.get('ADSC_CONTROL_CACHE')
    if not root:
        root = os.path.join(os.environ.get('XDG_CACHE_HOME') or
                            os.path.join(os.path.expanduser('~'), '.cache'),
                            'adsc_control')
    return os.path.join(root, 'numba')


_FALLBACK = {}                  # configured directory -> private one
_LOCK = threading.RLock()


def cache_dir():
    """Where generated sources and their compiled code are kept.

    ``$ADSC_CONTROL_CACHE/numba`` if that variable is set, else
    ``$XDG_CACHE_HOME/adsc_control/numba`` (``~/.cache/...``); if that
    directory proved unusable in this process, the private temporary
    directory used instead (removed at exit).
    """
    configured = _configured()
    return _FALLBACK.get(configured, configured)


def _warn(message):
    warnings.warn(message, CacheWarning, stacklevel=2)


def _fall_back(directory, exc):
    """A private temporary directory standing for `directory`."""
    with _LOCK:
        configured = _configured()
        private = _FALLBACK.get(configured)
        if private is None or private == directory:
            private = tempfile.mkdtemp(prefix='adsc_control_numba_')
            atexit.register(shutil.rmtree, private, True)
            _FALLBACK[configured] = private
            _warn(f"the engine's cache directory {directory} is unusable "
                  f"({type(exc).__name__}: {exc}); compiled code is kept in "
                  f"{private} for this process only (set "
                  f"ADSC_CONTROL_CACHE to a writable directory)")
        return private


def _read(path):
    """The text of `path`; None if there is none, False if it is not
    text (a damaged file)."""
    try:
        with open(path, encoding='utf-8') as f:
            return f.read()
    except (OSError, ValueError) as exc:        # ValueError: not UTF-8
        return False if isinstance(exc, ValueError) else None


def _discard_compiled(path):
    """Remove what numba compiled from the module at `path`."""
    stem = os.path.splitext(os.path.basename(path))[0]
    pattern = os.path.join(glob.escape(os.path.dirname(path)),
                           '__pycache__', glob.escape(stem) + '.*')
    for name in glob.glob(pattern):
        try:
            os.unlink(name)
        except OSError:
            pass


def write_once(path, source):
    """Write `source` to `path` unless the file holds it already.

    An existing file is never rewritten (numba's cache checks its time
    stamp), and a new one appears whole: written aside, then linked. A
    file of other contents is damaged (its name is the hash of its
    contents): it is replaced, what numba compiled from it removed, with
    a `CacheWarning`.
    """
    current = _read(path)
    if current == source:
        return
    os.makedirs(os.path.dirname(path), exist_ok=True)
    tmp = f'{path}.{os.getpid()}.{threading.get_ident()}.tmp'
    with open(tmp, 'w', encoding='utf-8') as f:
        f.write(source)
    if current is None:
        try:
            os.link(tmp, path)          # fails if the file is there
        except FileExistsError:
            current = _read(path)
            if current == source:       # another process was quicker
                os.unlink(tmp)
                return
        except OSError:
            pass                        # no hard links here
        else:
            os.unlink(tmp)
            return
    os.replace(tmp, path)
    if current is not None:
        _discard_compiled(path)
        _warn(f"the engine's cache entry {os.path.basename(path)} in "
              f"{os.path.dirname(path)} was damaged; it was replaced, and "
              f"is compiled again")


def store(name, source):
    """The path of the file `name` of the cache directory, holding
    `source` (see `write_once`); in a private temporary directory, with
    a `CacheWarning`, if the cache directory cannot be written."""
    directory = cache_dir()
    try:
        write_once(os.path.join(directory, name), source)
    except OSError as exc:
        directory = _fall_back(directory, exc)
        write_once(os.path.join(directory, name), source)
    return os.path.join(directory, name)


# -- numba's own files ----------------------------------------------------------

def _damaged_indexes(exc):
    """The index files of numba's cache that `exc` was raised loading."""
    found, seen = [], set()
    while exc is not None and id(exc) not in seen:
        seen.add(id(exc))
        tb = exc.__traceback__
        while tb is not None:
            frame = tb.tb_frame
            if frame.f_globals.get('__name__') == 'numba.core.caching':
                owner = frame.f_locals.get('self')
                owner = getattr(owner, '_cache_file', owner)
                index = getattr(owner, '_index_path', None)
                if isinstance(index, str) and index not in found:
                    found.append(index)
            tb = tb.tb_next
        exc = exc.__cause__ or exc.__context__
    return found


def _discard_index(index):
    """Remove an index file of numba's and its data files."""
    stem = index[:-len('.nbi')] if index.endswith('.nbi') else index
    for name in [index] + glob.glob(glob.escape(stem) + '.*.nbc'):
        try:
            os.unlink(name)
        except OSError:                 # gone already, or not ours
            pass


def recovering(action):
    """``action()``, run again if it failed loading numba's disk cache.

    The entries that failed to load are discarded first (so that they
    are compiled again), each with one `CacheWarning` naming it and its
    directory; an entry that fails again, and any other error, propagate.
    """
    discarded = set()
    while True:
        try:
            return action()
        except Exception as exc:        # filtered: re-raised unless numba's
            damaged = [i for i in _damaged_indexes(exc)
                       if i not in discarded]
            if not damaged:
                raise
            reason = f"{type(exc).__name__}: {exc}"
        for index in damaged:
            _discard_index(index)
            discarded.add(index)
            warnings.warn(
                f"numba's cache entry {os.path.basename(index)} in "
                f"{os.path.dirname(index)} failed to load ({reason}); it "
                f"was discarded, and is compiled again", CacheWarning,
                stacklevel=2)


# -- the hash -----------------------------------------------------------------

def _code_parts(code, names):
    """What in a code object shapes compiled code (no file, line)."""
    names.update(code.co_names)
    parts = [code.co_code.hex(), repr((
        code.co_argcount, code.co_posonlyargcount, code.co_kwonlyargcount,
        code.co_flags, code.co_names, code.co_varnames, code.co_freevars,
        code.co_cellvars))]
    for const in code.co_consts:
        if isinstance(const, types.CodeType):
            parts += _code_parts(const, names)
        else:
            parts.append(_value(const, set()))
    return parts


def _function(fn, seen):
    if id(fn) in seen:
        return f'<recursion {fn.__qualname__}>'
    seen = seen | {id(fn)}
    names = set()
    parts = [fn.__module__ or '', fn.__qualname__]
    parts += _code_parts(fn.__code__, names)
    parts.append(_value(fn.__defaults__, seen))
    parts.append(_value(fn.__kwdefaults__, seen))
    for cell in fn.__closure__ or ():
        try:
            parts.append(_value(cell.cell_contents, seen))
        except ValueError:              # an empty cell
            parts.append('<empty cell>')
    for name in sorted(names):
        if name in fn.__globals__:
            parts.append(f'{name}={_value(fn.__globals__[name], seen)}')
    return '(' + ', '.join(parts) + ')'


def _value(v, seen):
    """A stable description of a value a compiled function may freeze."""
    if v is None or isinstance(v, (bool, int, str, bytes)):
        return f'{type(v).__name__}:{v!r}'
    if isinstance(v, float):
        return f'float:{v.hex()}'
    if isinstance(v, (complex, np.generic)):
        return f'{type(v).__name__}:{v!r}'
    if isinstance(v, (tuple, list)):
        return (type(v).__name__ + '[' + ', '.join(_value(e, seen)
                                                    for e in v) + ']')
    if isinstance(v, (frozenset, set)):
        return 'set{' + ', '.join(sorted(_value(e, seen) for e in v)) + '}'
    if isinstance(v, dict):
        return 'dict{' + ', '.join(sorted(
            f'{_value(a, seen)}: {_value(b, seen)}' for a, b in v.items()))\
            + '}'
    if isinstance(v, np.ndarray):
        return (f'ndarray:{v.dtype.str}:{v.shape}:'
                + hashlib.sha256(np.ascontiguousarray(v).tobytes())
                .hexdigest())
    if isinstance(v, types.ModuleType):
        return f'module:{v.__name__}'
    if isinstance(v, types.FunctionType):
        return _function(v, seen)
    if hasattr(v, 'py_func') and isinstance(v.py_func, types.FunctionType):
        return 'dispatcher' + _function(v.py_func, seen)   # numba's
    if isinstance(v, Constant):
        return f'Constant:{_value(v.value, seen)}'
    if isinstance(v, functools.partial):
        return ('partial(' + _value(v.func, seen) + ', '
                + _value(v.args, seen) + ', '
                + _value(v.keywords, seen) + ')')
    if isinstance(v, (types.BuiltinFunctionType, np.ufunc)):
        return f'builtin:{getattr(v, "__module__", "")}.{v.__name__}'
    if isinstance(v, type):
        return f'class:{v.__module__}.{v.__qualname__}'
    text = repr(v)
    if ' at 0x' in text:                # an address: not stable
        text = ''
    return f'{type(v).__module__}.{type(v).__qualname__}:{text}'


def fingerprint(source, links):
    """The hash naming a generated module: its source and linked code.

    `links` is `Layout.links`; each function enters by its code object
    (bytecode, constants, names), its defaults and closure values and the
    values of the globals it reads, recursively, so that a change in any
    of them gives another hash, and a parameter value never does.
    """
    h = hashlib.sha256(VERSION.encode())
    h.update(source.encode())
    for name in sorted(links):
        link = links[name]
        h.update(f'\n{name} {link.role} {link.kinds} '
                 f'{_value(link.obj, set())}'.encode())
    return h.hexdigest()[:24]
