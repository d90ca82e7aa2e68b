"""Plant parameters from lab measurements (``maglev identify``).

One module per fit family (:mod:`.linear`, :mod:`.exponential`, :mod:`.inductance`), the theses'
own pairwise and averaging methods in :mod:`.thesis`, and :mod:`.run`, which runs the fits of a
spec's ``measurements`` section and says which parameters they replace.  See
``docs/identification.md``.
"""

from maglev_design.identify.result import FitParameter, FitResult, IdentificationError, Pair
from maglev_design.identify.run import FitReport, Identification, UsedValue, fitted_values, identify

__all__ = [
    "FitParameter", "FitReport", "FitResult", "Identification", "IdentificationError", "Pair", "UsedValue",
    "fitted_values", "identify",
]  # fmt: skip
