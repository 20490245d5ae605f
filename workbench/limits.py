"""Resource limits: refuse a run whose output would not fit, before it runs.

A simulation keeps its trajectories in memory (and the report writes them
out); their size is known before anything is computed -- time points times
signals times 8 bytes -- so a run that would need more than the limit is
refused with a message naming the settings that make it large, instead of
growing until the machine runs out of memory. Documented in docs/designs.md
(``[limits]``); the API takes ``max_memory`` [bytes].
"""

from .errors import ResourceLimitError

__all__ = ["MAX_MEMORY", "check_memory", "format_bytes"]

#: Default limit on the memory a run's trajectories may take [bytes].
MAX_MEMORY = 500 * 2**20


def format_bytes(count: float) -> str:
    """``"3.8 GB"``: a size for messages.

    Parameters
    ----------
    count : int or float
        A size [bytes].

    Returns
    -------
    str
    """
    for unit, size in (("GB", 2**30), ("MB", 2**20), ("kB", 2**10)):
        if count >= size:
            return f"{count / size:.3g} {unit}"
    return f"{count:.0f} bytes"


def check_memory(
    points: float, signals: float, limit: float, what: str, hint: str = "max_memory"
) -> float:
    """Refuse `points` x `signals` float64 values beyond `limit` bytes.

    Parameters
    ----------
    points, signals : int or float
        Time points and signals per point the run would keep.
    limit : int
        [bytes].
    what : str
        What sets the size, for the message (``"simulation.duration 1e+05 s
        at simulation.time_step 0.01 s"``).
    hint : str
        How to raise the limit.

    Returns
    -------
    float
        The memory the values take [bytes].

    Raises
    ------
    ResourceLimitError
        If that is more than `limit`.
    """
    need = float(points) * float(signals) * 8.0
    if need > limit:
        raise ResourceLimitError(
            f"{what}: {float(points):.3g} time points x {int(signals)} signals would need "
            f"{format_bytes(need)}; the limit is {format_bytes(limit)} ({hint})"
        )
    return need
