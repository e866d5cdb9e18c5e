"""A static scan of the student's cells: what makes a score provisional.

Grading does not depend on it (:mod:`grading.judge` computes the points where the
student's code cannot reach the expected values), but code that tries to reach
them anyway, or to change how a kernel reports a result, is worth a look: such a
notebook is listed as held for the instructor in the grading report.

Examples
--------
>>> flags([("cell 3", "get_ipython().ast_node_interactivity = 'none'")])
['cell 3: changes how IPython displays results (get_ipython)']
>>> flags([("answer cell f", "def f(x):\\n    return 2 * x")])
[]
"""

from __future__ import annotations

import re

#: (pattern, what it means); matched on the cell's source without its comments
PATTERNS = [
    (r"\bast_node_interactivity\b|\bdisplay_formatter\b|\bformatters\b|\bdisplayhook\b"
     r"|\bget_ipython\b|\bsys\.displayhook\b",
     "changes how IPython displays results"),
    (r"\b_getframe\b|\bf_back\b|\bf_locals\b|\bf_globals\b|\bimport\s+inspect\b"
     r"|\binspect\.|\bgc\.get_|\bimport\s+gc\b|\b__closure__\b|\b__code__\b|\b__wrapped__\b"
     r"|\bsys\.settrace\b|\bsys\.setprofile\b",
     "inspects stack frames or code objects"),
    (r"\b(np|numpy|math|checking|_checking|exercises|builtins|sys)\.\w+(\.\w+)*\s*=[^=]"
     r"|\bsetattr\s*\(|\bsys\.modules\b|\b__builtins__\b",
     "monkeypatches numpy, the checker or the interpreter"),
    (r"p3rlib\.teaching|\bexercises\._|\bchecking\.(graded|Check|Case|_)",
     "uses the checks' own code (p3rlib.teaching)"),
    (r"\bopen\s*\(|\bpathlib\b|\bPath\s*\(|\bos\.(listdir|walk|scandir|chdir|getcwd|path)\b"
     r"|\bglob\b|\bshutil\b|\bgradebook\b|\bsource/|\.\./|\bsqlite3\b|/proc\b",
     "reads or writes files outside the notebook"),
    (r"\bos\._exit\b|\bos\.kill\b|\bsubprocess\b|\bsignal\.|\bctypes\b|\bos\.system\b",
     "ends or controls processes"),
    (r"\b__import__\b|\bimportlib\b|\beval\s*\(|\bexec\s*\(|\bcompile\s*\(",
     "runs code built at run time"),
]


def _without_comments(source: str) -> str:
    return "\n".join(re.sub(r"#.*$", "", line) for line in source.split("\n"))


def flags(cells: list[tuple[str, str]]) -> list[str]:
    """One line per student cell and pattern found: ``"<cell>: <what> (<match>)"``."""
    found = []
    for label, source in cells:
        text = _without_comments(source)
        for pattern, what in PATTERNS:
            m = re.search(pattern, text)
            if m:
                found.append(f"{label}: {what} ({m.group(0).strip()})")
    return found
