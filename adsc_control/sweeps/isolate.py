"""Find the scenario that killed a worker: rerun alone, fresh process.

When a worker process dies (``os._exit``, a signal, the kernel's
out-of-memory killer, a crash in compiled code), the executor can only
say that a chunk of scenarios, or all chunks then pending, lost their
worker. `Isolator` reruns such scenarios one at a time in a fresh
process of its own: a scenario whose process dies again is the culprit
and becomes a failed row saying how the process ended (exit code or
signal); every other scenario gets its row as usual, the same numbers as
in any worker.
"""

import concurrent.futures as cf
import multiprocessing
import signal
import threading

from .worker import failed_row, run_chunk

__all__ = ['Isolator', 'how_it_ended', 'worker_died']

_POLL_S = 0.2


def worker_died(exc):
    """Whether an executor's error says a worker process died.

    `concurrent.futures.BrokenExecutor` (a ProcessPoolExecutor's
    ``BrokenProcessPool``, loky's ``TerminatedWorkerError``) or dask's
    ``KilledWorker`` (raised once a task's workers died more often than
    ``distributed.scheduler.allowed-failures``).
    """
    return isinstance(exc, cf.BrokenExecutor) or \
        type(exc).__name__ == 'KilledWorker'


def how_it_ended(exitcode):
    """A process's end in words: ``'killed by signal 9 (SIGKILL)'``."""
    if exitcode is None:
        return "how it ended is unknown"
    if exitcode < 0:
        try:
            name = signal.Signals(-exitcode).name
        except ValueError:
            name = "unknown signal"
        return f"killed by signal {-exitcode} ({name})"
    return f"exit code {exitcode}"


def _child(conn, token, payload, blocks, jobs, options):
    """Run `jobs` one at a time; send ('row', result) after each."""
    try:
        for job in jobs:
            conn.send(('row', run_chunk(token, payload, blocks, [job],
                                        options)[0]))
        conn.send(('end', None))
    except BaseException as exc:       # a sweep-wide error: pass it on
        try:
            conn.send(('raise', exc))
        except Exception:
            conn.send(('raise', RuntimeError(f"{type(exc).__name__}: "
                                             f"{exc}")))
    finally:
        conn.close()


class Isolator:
    """Rerun scenarios one by one in fresh processes, in the background.

    Parameters
    ----------
    target : Target
        The sweep's target (for the failed rows' time points).
    token : str
        The sweep's identity.
    payload : bytes or Target
        What the workers are sent.
    options : dict
        The sweep's options.
    context : multiprocessing context, optional
        How to start the processes (default: the platform's, as a
        ProcessPoolExecutor does); give the pool's own.
    """

    def __init__(self, target, token, payload, options, context=None):
        self.target, self.token = target, token
        self.payload, self.options = payload, options
        self.context = context if context is not None else \
            multiprocessing.get_context()
        self._stop = threading.Event()
        self._process = None
        self._threads = cf.ThreadPoolExecutor(
            1, thread_name_prefix='sweep-isolate')

    def submit(self, jobs, blocks, seen):
        """Rerun `jobs`; a Future of their results (as `run_chunk`).

        `seen` is what the executor reported (``'BrokenProcessPool'``).
        """
        return self._threads.submit(self._isolate, list(jobs), blocks, seen)

    def close(self):
        """Stop: end a process still running and the thread."""
        self._stop.set()
        process = self._process
        if process is not None and process.is_alive():
            process.terminate()
        self._threads.shutdown(wait=True, cancel_futures=True)

    def _isolate(self, jobs, blocks, seen):
        out = []
        while jobs:
            got, exitcode = self._run_fresh(jobs, blocks, out)
            if got == len(jobs):
                break
            culprit, jobs = jobs[got], jobs[got + 1:]
            out.append(failed_row(self.target, culprit, self.options, (
                f"worker died: the process running this scenario ended "
                f"({how_it_ended(exitcode)}), also when the scenario was "
                f"rerun alone in a fresh worker (the executor reported "
                f"{seen})")))
        return out

    def _run_fresh(self, jobs, blocks, out):
        """Run `jobs` in a new process until it ends or dies.

        Returns how many gave their row, and the process's exit code.
        """
        if self._stop.is_set():
            raise cf.CancelledError()
        receive, send = self.context.Pipe(duplex=False)
        process = self.context.Process(
            target=_child, args=(send, self.token, self.payload, blocks,
                                 jobs, self.options),
            name='sweep-isolate', daemon=True)
        self._process = process
        process.start()
        send.close()                # ours: EOF when the child is gone
        got = 0
        try:
            while True:
                if self._stop.is_set():
                    process.terminate()
                    raise cf.CancelledError()
                if not receive.poll(_POLL_S):
                    continue
                try:
                    tag, value = receive.recv()
                except (EOFError, OSError):
                    break           # the process died
                if tag == 'row':
                    out.append(value)
                    got += 1
                elif tag == 'raise':
                    raise value
                else:
                    break
        finally:
            receive.close()
            process.join()
            self._process = None
        return got, process.exitcode
