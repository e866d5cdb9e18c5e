"""The command line and the one-call reproduction: the top layer.

``python -m p3rlib reproduce | simulate | sweep`` (:func:`main`), and
:func:`reproduce`, which fits, simulates and writes every figure, CSV and the
scorecard into one folder; :mod:`p3rlib.files` is the one way they write
files (checked before the work, staged next to the target, all or nothing).
"""

from .commands import USAGE_ERROR, main
from .reproduction import FIGURES, FILES, reproduce

__all__ = ["main", "USAGE_ERROR", "reproduce", "FIGURES", "FILES"]
