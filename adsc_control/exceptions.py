"""The package's warning categories, for users to filter ours.

Every warning adsc_control issues is an `AdscWarning`, of one of these
subclasses; filter them as a group, for example::

    import warnings
    import adsc_control as ac
    warnings.simplefilter('error', ac.AdscWarning)

Errors are the standard ``ValueError`` and ``TypeError`` (bad input, at
construction) and `adsc_control.SimulationError` (a run that fails).
"""

__all__ = ['AdscWarning', 'ParameterWarning', 'SolverWarning',
           'EngineWarning', 'CacheWarning', 'AdscDeprecationWarning']


class AdscWarning(UserWarning):
    """Base class of every warning adsc_control issues."""


class ParameterWarning(AdscWarning):
    """A parameter value outside the paper's assumptions (such as
    rho > 1), or one that the run uses differently than given."""


class SolverWarning(AdscWarning):
    """A solver option adjusted to what the solver can do (an rtol below
    100 machine epsilons)."""


class EngineWarning(AdscWarning):
    """The engine asked for is not available and another one runs."""


class CacheWarning(AdscWarning):
    """The engine's disk cache was damaged or unusable, and worked around
    (the run is not affected; only the time to compile)."""


class AdscDeprecationWarning(AdscWarning, DeprecationWarning):
    """A name of ours that goes away in the next release (a
    `DeprecationWarning` too, shown by default where it is called from
    ``__main__`` and in tests, as Python's own)."""
