"""The command line and the one-call reproduction: the top layer.

``python -m p3rlib reproduce | simulate | sweep | export`` (:func:`main`),
:func:`reproduce`, which fits, simulates and writes every figure, CSV and the
scorecard into one folder, and :func:`export_html`, which executes the notebooks
into HTML pages; :mod:`p3rlib.files` is the one way they write files (checked
before the work, staged next to the target, all or nothing).

:func:`reproduce`, :func:`export_html` and the constants of
:mod:`p3rlib.cli.reproduction` are imported on first use: ``python -m p3rlib
--help`` and a bad argument answer before matplotlib and the studies are
loaded, and ``reproduce`` shows a progress bar while they load.
"""

from .arms import (
    ARM_OPTIONS,
    ROBOTS,
    add_arm_options,
    arm_options_given,
    arm_scenario_of,
    robot_name,
    simulate_arm_command,
)
from .commands import USAGE_ERROR, main, summary_text
from .options import (
    DEFAULT_DPI,
    FIGURE_FORMATS,
    MAX_DPI,
    MIN_DPI,
    check_dpi,
    figure_formats,
)

#: Name -> the module it comes from, imported on first use.
_LAZY = {"reproduce": "reproduction", "FIGURES": "reproduction", "FILES": "reproduction",
         "output_files": "reproduction", "export_html": "export", "find_notebooks": "export",
         "default_notebooks": "export", "FOLDERS": "export"}

__all__ = ["main", "USAGE_ERROR", "summary_text", "FIGURE_FORMATS", "DEFAULT_DPI",
           "MIN_DPI", "MAX_DPI", "figure_formats", "check_dpi", "ROBOTS", "ARM_OPTIONS",
           "robot_name", "add_arm_options", "arm_options_given", "arm_scenario_of",
           "simulate_arm_command",
           *_LAZY]


def __getattr__(name):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(f"{__name__}.{_LAZY[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
