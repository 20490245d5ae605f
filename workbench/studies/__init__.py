"""Design studies: study files, their runs (in one process or on Dask) and
their results store (`workbench.studies.study`, docs/studies.md)."""

from .spec import Parameter, StudySpec, read_study
from .store import ResultStore, StoreBusyError, case_key
from .study import Study, StudyRun

__all__ = [
    "Parameter",
    "ResultStore",
    "StoreBusyError",
    "Study",
    "StudyRun",
    "StudySpec",
    "case_key",
    "read_study",
]
