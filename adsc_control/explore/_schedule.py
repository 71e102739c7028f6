"""When the explorer reruns: at once after a single change, once after a
batch of changes, not at all when nothing changed; and the notes on the
values (clamped, refused), which wait for the run they belong to."""

import contextlib


class _Schedule:
    """Decides when `run` is called, and keeps the pending notes.

    Parameters
    ----------
    run : callable
        ``run()``: rerun and redraw (it calls `starting`).
    show_notes : callable
        ``show_notes()``: show the pending notes without a run (it calls
        `take_notes`).
    state : callable
        ``state()``: what a run depends on, to tell whether anything
        changed since the last one.
    """

    def __init__(self, run, show_notes, state):
        self._run, self._show_notes, self._state = run, show_notes, state
        self._depth = 0
        self._notes = []
        self._last = None

    @contextlib.contextmanager
    def hold(self):
        """Change several controls, then decide once (`settle`)."""
        self._depth += 1
        try:
            yield
        finally:
            self._depth -= 1

    @property
    def held(self):
        """Whether changes are being batched (inside `hold`)."""
        return self._depth > 0

    def changed(self):
        """A control changed: rerun now, unless in a batch."""
        if not self.held:
            self._run()

    def note(self, note, changes):
        """A value was clamped or refused: shown with the run it changes,
        or at once if none follows."""
        self._notes.append(note)
        if not changes and not self.held:
            self._show_notes()

    def take_notes(self):
        """The pending notes as one notice (None if none); they are shown
        from now on."""
        notice, self._notes = '; '.join(self._notes) or None, []
        return notice

    def starting(self):
        """A run starts with the controls as they are now."""
        self._last = self._state()

    def settle(self):
        """After a batch: rerun if a control changed since the last run;
        else show the pending notes (a refused or clamped value) without
        a run."""
        if self._state() != self._last:
            self._run()
        elif self._notes:
            self._show_notes()
