"""A sweep's results as a pandas table and an xarray Dataset."""

import numpy as np

__all__ = ['table', 'dataset']


def table(columns, results, target):
    """One row per scenario: its columns, then its figures of merit."""
    import pandas as pd
    names = []
    for cols in columns:
        names.extend(k for k in cols if k not in names)
    records = [{**cols, **row} for cols, (row, _) in zip(columns, results)]
    frame = pd.DataFrame.from_records(records)
    frame.index = pd.RangeIndex(len(records), name='scenario')
    frame = frame[names + [c for c in frame.columns if c not in names]]
    for name in names:
        values = frame[name]
        if values.dtype == object and values.isna().any():
            frame[name] = values.astype(object).where(values.notna(), None)
    number = getattr(target.case, 'number', None)
    frame.attrs['case'] = target.system.name if number is None else number
    frame.attrs['t_final'] = target.T
    return frame


def dataset(results, keep, frame, time):
    """The kept trajectories over (scenario, time).

    `time` is the longest grid of the scenarios.
    """
    import xarray as xr
    longest = len(time)
    data = {}
    for name in keep:
        array = np.full((len(results), longest), np.nan)
        for k, (_, traces) in enumerate(results):
            trace = traces[name]
            array[k, :trace.size] = trace
        data[name] = (('scenario', 'time'), array)
    ds = xr.Dataset(data, coords={'scenario': frame.index.to_numpy(),
                                  'time': np.asarray(time, dtype=float)})
    ds['time'].attrs['units'] = 's'
    return ds
