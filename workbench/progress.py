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
from typing import Any, Protocol, Self, TextIO, cast

from tqdm import tqdm

from .checks import described
from .errors import ArgumentTypeError

__all__ = ["QUIET", "Progress", "ProgressLike", "check_progress"]


# Two classes, since a protocol's own constructor takes (*args, **kwargs),
# which tests/test_api_docs.py would count as arguments to document.
class _Stages(Protocol):
    """Starts stages: ``progress(stage, total, unit)``."""

    def __call__(self, stage: str, total: int | None = None, unit: str = "step") -> None:
        """End the running stage and start `stage` (of `total` steps)."""


class ProgressLike(_Stages, Protocol):
    """What a long computation calls on its progress: a `Progress` or `QUIET`.

    Attributes
    ----------
    enabled : bool
        Whether anything is shown.
    """

    enabled: bool

    def advance(self, steps: int = 1) -> None:
        """Count `steps` more of the running stage.

        Parameters
        ----------
        steps : int
            Steps done since the last call.
        """

    def note(self, text: str) -> None:
        """Show `text` after the running stage's bar.

        Parameters
        ----------
        text : str
            A short note (``"3 failed"``).
        """

    def discard(self) -> None:
        """End the running stage without a line."""

    def close(self) -> None:
        """End the running stage, printing its line."""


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

    _stage: str | None
    _bar: Any  # a tqdm bar, or None
    _unit: str

    def __init__(
        self, label: str, stream: TextIO | None = None, enabled: bool | None = None
    ) -> None:
        self.label = label
        self.stream = sys.stderr if stream is None else stream
        if enabled is None:
            enabled = bool(getattr(self.stream, "isatty", lambda: False)())
        self.enabled = enabled
        self._stage = self._bar = None
        self._started = 0.0

    def __call__(self, stage: str, total: int | None = None, unit: str = "step") -> None:
        """End the running stage and start `stage` (of `total` steps).

        Parameters
        ----------
        stage : str
            Its name, for the bar and the line.
        total : int, optional
            Its number of steps, if known.
        unit : str
            What a step is (``"design"``), for the bar and the line.
        """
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

    def advance(self, steps: int = 1) -> None:
        """Count `steps` more of the running stage.

        Parameters
        ----------
        steps : int
            Steps done since the last call.
        """
        if self._bar is not None:
            self._bar.update(steps)

    def note(self, text: str) -> None:
        """Show `text` after the running stage's bar (say, ``"3 failed"``).

        Parameters
        ----------
        text : str
            A short note.
        """
        if self._bar is not None:
            self._bar.set_postfix_str(text, refresh=False)

    def discard(self) -> None:
        """End the running stage without a line (it had nothing to do)."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None
        self._stage = None

    def close(self) -> None:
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

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class _Quiet:
    """A progress that shows nothing (API calls)."""

    enabled = False

    def __repr__(self) -> str:
        return "QUIET"

    def __call__(self, stage: str, total: int | None = None, unit: str = "step") -> None:
        pass

    def advance(self, steps: int = 1) -> None:
        pass

    def note(self, text: str) -> None:
        pass

    def discard(self) -> None:
        pass

    def close(self) -> None:
        pass


#: Shows nothing.
QUIET: ProgressLike = _Quiet()


#: What a progress must have besides being callable (`ProgressLike`).
_PROGRESS_METHODS = ("advance", "note", "discard", "close")


def check_progress(value: object, name: str = "progress") -> ProgressLike:
    """`value`, checked to be a progress: callable, with ``advance``, ``note``,
    ``discard`` and ``close`` (a `Progress`, `QUIET` or the like).

    Parameters
    ----------
    value : object
        The argument as given.
    name : str
        Argument name used in error messages.

    Returns
    -------
    ProgressLike
        `value` itself.

    Raises
    ------
    ArgumentTypeError
        If `value` is not a progress (None included: pass `QUIET`).
    """
    missing = [method for method in _PROGRESS_METHODS if not callable(getattr(value, method, None))]
    if not callable(value) or missing:
        raise ArgumentTypeError(
            f"{name} must be a workbench.progress.Progress (or QUIET for none); "
            f"got {described(value)}"
        )
    return cast(ProgressLike, value)
