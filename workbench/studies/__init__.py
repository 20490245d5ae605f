"""Design studies: the results store (more to come: study files, Dask runs)."""

from .store import ResultStore, StoreBusyError, case_key

__all__ = ["ResultStore", "StoreBusyError", "case_key"]
