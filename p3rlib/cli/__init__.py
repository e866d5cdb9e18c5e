"""The command line and the one-call reproduction: the top layer.

``python -m p3rlib reproduce | simulate | sweep`` (:func:`main`), and
:func:`reproduce`, which fits, simulates and writes every figure, CSV and the
scorecard into one folder.
"""

from .commands import USAGE_ERROR, main
from .reproduction import FIGURES, reproduce

__all__ = ["main", "USAGE_ERROR", "reproduce", "FIGURES"]
