"""Progress of long commands on stderr: a bar on a terminal, nothing when piped.

A `Progress` is called with the name of each stage as it starts (and,
optionally, how many steps it has); when a stage ends -- the next one
starts, or `close` -- one line gives its name and its own duration:

    workbench report: comparison (7 designs): 2.3 s

On a terminal a `tqdm` bar shows the running stage (count, elapsed and,
with a count, the time left) and is cleared when the stage ends. Where
stderr is not a terminal, or with ``enabled=False`` (``--quiet``), nothing
is printed. `QUIET` does nothing at all, for API calls without progress.
"""

import sys
import time

from tqdm import tqdm

__all__ = ["QUIET", "Progress"]


class Progress:
    """Stage lines and bars for one command (see the module).

    Parameters
    ----------
    label : str
        Starts every line (``"workbench report"``).
    stream : file, optional
        Default ``sys.stderr``.
    enabled : bool, optional
        Default: whether `stream` is a terminal.
    """

    def __init__(self, label, stream=None, enabled=None):
        self.label = label
        self.stream = sys.stderr if stream is None else stream
        if enabled is None:
            enabled = bool(getattr(self.stream, "isatty", lambda: False)())
        self.enabled = enabled
        self._stage = self._bar = None
        self._started = 0.0

    def __call__(self, stage, total=None, unit="step"):
        """End the running stage and start `stage` (of `total` steps)."""
        self.close()
        self._stage, self._started = stage, time.perf_counter()
        self._unit = unit
        if self.enabled:
            self._bar = tqdm(
                total=total,
                desc=f"{self.label}: {stage}",
                unit=unit,
                leave=False,
                file=self.stream,
                dynamic_ncols=True,
                mininterval=0.2,
            )

    def advance(self, steps=1):
        """Count `steps` more of the running stage."""
        if self._bar is not None:
            self._bar.update(steps)

    def note(self, text):
        """Show `text` after the running stage's bar (say, ``"3 failed"``)."""
        if self._bar is not None:
            self._bar.set_postfix_str(text, refresh=False)

    def discard(self):
        """End the running stage without a line (it had nothing to do)."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None
        self._stage = None

    def close(self):
        """End the running stage, printing its line."""
        if self._stage is None:
            return
        elapsed = time.perf_counter() - self._started
        if self._bar is not None:
            count = self._bar.n
            self._bar.close()
            self._bar = None
            what = f" ({count} {self._unit}{'s' if count != 1 else ''})" if count else ""
            print(
                f"{self.label}: {self._stage}{what}: {elapsed:.1f} s", file=self.stream, flush=True
            )
        self._stage = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class _Quiet:
    """A progress that shows nothing (API calls)."""

    enabled = False

    def __call__(self, stage, total=None, unit="step"):
        pass

    def advance(self, steps=1):
        pass

    def note(self, text):
        pass

    def discard(self):
        pass

    def close(self):
        pass


#: Shows nothing.
QUIET = _Quiet()
