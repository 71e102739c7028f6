"""A sweep's dispatch: chunks of jobs to an executor, results back.

A worker process that dies takes its chunk with it, and a process pool
breaks: every chunk then pending fails with ``BrokenProcessPool`` (dask
raises ``KilledWorker`` for the task it retried on workers that died).
`run` keeps every row that came back, rebuilds a broken process pool
(one of the same size and start method) and goes on, and hands the
chunks that lost their worker to an `Isolator`, which reruns their
scenarios one at a time in fresh processes: the one that dies again is a
failed row saying so, every other gets its row.
"""

import collections
import concurrent.futures as cf
import os
import time

from .isolate import Isolator, worker_died
from .worker import run_chunk, warm

__all__ = ['run', 'workers']


def workers(executor):
    """How many tasks `executor` runs at once (a guess)."""
    from .driver import SerialExecutor
    if isinstance(executor, SerialExecutor):
        return 1
    count = getattr(executor, '_max_workers', None)
    if isinstance(count, int) and count > 0:
        return count
    client = getattr(executor, '_client', None)        # dask's
    if client is not None:
        try:
            return max(1, sum(client.nthreads().values()))
        except Exception:                              # pragma: no cover
            pass
    cpus = os.cpu_count()
    return 1 if cpus is None else cpus


class _Pool:
    """The executor the chunks go to, rebuilt when it breaks.

    A ProcessPoolExecutor broken by a dead worker is replaced by a new
    one with its size, start method and initializer; those made here are
    shut down by `close`. A caller's broken pool is left as it is.
    """

    def __init__(self, executor):
        self.current, self.generation, self._made = executor, 0, []

    def context(self):
        """The multiprocessing context of the pool, if it has one."""
        return getattr(self.current, '_mp_context', None)

    def submit(self, fn, *args):
        """Submit; on a broken pool rebuild it once and submit again."""
        try:
            return self.current.submit(fn, *args), self.generation
        except cf.BrokenExecutor:
            self.rebuild(self.generation)
            return self.current.submit(fn, *args), self.generation

    def rebuild(self, generation):
        """Replace the pool of `generation` if it is still the current."""
        if generation != self.generation:
            return                  # already replaced
        old = self.current
        if not isinstance(old, cf.ProcessPoolExecutor):
            return                  # dask and others heal themselves
        new = cf.ProcessPoolExecutor(
            old._max_workers, mp_context=getattr(old, '_mp_context', None),
            initializer=getattr(old, '_initializer', None),
            initargs=getattr(old, '_initargs', ()),
            max_tasks_per_child=getattr(old, '_max_tasks_per_child', None))
        if old in self._made:
            old.shutdown(wait=False, cancel_futures=True)
        self._made.append(new)
        self.current, self.generation = new, generation + 1

    def close(self):
        for pool in self._made:
            pool.shutdown(wait=True, cancel_futures=True)


def _blocks_of(blocks, structures):
    return {s[1]: blocks[s[1]] for s in structures
            if s is not None and s[0] == 'block'}


def _bar(total, progress, desc='sweep', unit='scenario', leave=True):
    if not progress:
        return _NoBar()
    from tqdm.auto import tqdm
    return tqdm(total=total, unit=unit, desc=desc, smoothing=0.05,
                leave=leave)


class _NoBar:
    def update(self, count):
        pass

    def close(self):
        pass


def _warm(pool, token, payload, blocks, jobs, options, progress,
          warmed=()):
    """One task per loop structure: each program compiled by one worker.

    The others load it from numba's disk cache. A worker that dies here
    only costs the warm-up: the pool is rebuilt and the chunks go on.
    Structures in `warmed` (loaded by the driver before it forked the
    workers) are skipped. A bar of its own counts the structures
    compiled and is erased when done.
    """
    structures = [s for s in dict.fromkeys(job[1] for job in jobs)
                  if s not in warmed]
    if not structures:
        return
    bar = _bar(len(structures), progress, desc='sweep: compiling',
               unit='loop', leave=False)
    pending = {}
    for s in structures:
        future, generation = pool.submit(warm, token, payload,
                                         _blocks_of(blocks, [s]), s,
                                         options)
        pending[future] = generation
    try:
        for future in cf.as_completed(list(pending)):
            generation = pending.pop(future)
            try:
                future.result()
            except Exception as exc:
                if not worker_died(exc):
                    raise
                pool.rebuild(generation)
            bar.update(1)
    finally:
        bar.close()
        for future in pending:
            future.cancel()


def run(executor, target, token, payload, blocks, jobs, options, size,
        progress, warmed=(), timing=None):
    """Run `jobs` in chunks of `size` on `executor`; results by index.

    `token` names what the workers may keep (`worker.run_chunk`);
    `warmed` are structures the workers need not warm (they inherit
    them). Returns a list of ``(row, traces)``, one per job, in order;
    `timing`, a dict, receives ``compile_s`` and ``run_s``: the seconds
    of the warm-up and of the runs, each as its bar shows them.
    """
    chunks = collections.deque(jobs[i:i + size]
                               for i in range(0, len(jobs), size))
    pool = _Pool(executor)
    window = 2 * workers(executor) + 1
    results = [None] * len(jobs)
    timing = {} if timing is None else timing
    bar = _NoBar()
    isolator = None
    pending = {}                    # future -> (chunk, generation or None)
    in_pool = 0                     # of them, chunks on the pool
    try:
        start = time.perf_counter()
        if options['engine'] == 'numba':
            _warm(pool, token, payload, blocks, jobs, options, progress,
                  warmed)
        timing['compile_s'] = time.perf_counter() - start
        start = time.perf_counter()
        bar = _bar(len(jobs), progress)     # the rate and ETA of the runs
        while pending or chunks:
            while chunks and in_pool < window:
                chunk = chunks.popleft()
                mine = _blocks_of(blocks, [job[1] for job in chunk])
                future, generation = pool.submit(run_chunk, token, payload,
                                                 mine, chunk, options)
                pending[future] = (chunk, generation)
                in_pool += 1
            done, _ = cf.wait(pending, return_when=cf.FIRST_COMPLETED)
            for future in done:
                chunk, generation = pending.pop(future)
                in_pool -= generation is not None
                try:
                    out = future.result()
                except Exception as exc:
                    if generation is None or not worker_died(exc):
                        raise
                    pool.rebuild(generation)
                    if isolator is None:
                        isolator = Isolator(target, token, payload, options,
                                            pool.context())
                    mine = _blocks_of(blocks, [job[1] for job in chunk])
                    pending[isolator.submit(chunk, mine,
                                            type(exc).__name__)] = (chunk,
                                                                    None)
                    continue
                for index, row, traces in out:
                    results[index] = (row, traces)
                bar.update(len(out))
    except BaseException:
        for future in pending:
            future.cancel()
        raise
    finally:
        bar.close()
        timing['run_s'] = time.perf_counter() - start
        if isolator is not None:
            isolator.close()
        pool.close()
    return results
