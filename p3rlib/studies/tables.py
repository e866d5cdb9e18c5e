"""The one Markdown table writer of the library (scorecard, studies, notebooks)."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

__all__ = ["markdown_table", "short_number"]


def short_number(x) -> str:
    """A number in four significant digits, or scientific below 1e-3; ``n/a`` for NaN.

    Strings pass through unchanged.

    Examples
    --------
    >>> short_number(422.954), short_number(1.5e-5), short_number(float("nan")), short_number(0.0)
    ('423', '1.500e-05', 'n/a', '0')
    """
    if isinstance(x, str):
        return x
    if not math.isfinite(x):
        return "n/a"
    return f"{x:.4g}" if abs(x) >= 1e-3 or x == 0 else f"{x:.3e}"


def _cell(x, fmt: str | Callable) -> str:
    if callable(fmt):
        return fmt(x)
    if isinstance(x, str):
        return x
    if isinstance(x, float) and not math.isfinite(x):
        return "n/a"
    return format(x, fmt)


def markdown_table(rows: Sequence[dict],
                   columns: Sequence[tuple[str, str, str | Callable]] | None = None) -> str:
    """A Markdown table of ``rows``; ``columns`` are ``(key, header, format)`` triples.

    ``format`` is a format specification (``".2f"``) or a function of the value that
    returns its text (:func:`short_number`, for instance). Strings are written as
    they are, NaN as ``n/a``, and ``|`` inside a cell is escaped. Without
    ``columns``, every key of the first row in its order, headed by the key with
    ``_`` as a space, in :func:`short_number`.

    Examples
    --------
    >>> print(markdown_table([{"a": 1.23456, "b": "x"}], [("a", "A (m)", ".2f"), ("b", "B", "")]))
    | A (m) | B |
    |---|---|
    | 1.23 | x |
    >>> print(markdown_table([{"arm": "p3r", "peak_ratio": 2 / 3}]))
    | arm | peak ratio |
    |---|---|
    | p3r | 0.6667 |
    """
    if columns is None:
        if not rows:
            raise ValueError("rows is empty: give columns, or at least one row")
        columns = [(k, k.replace("_", " "), short_number) for k in rows[0]]
    out = ["| " + " | ".join(h for _, h, _ in columns) + " |",
           "|" + "---|" * len(columns)]
    for r in rows:
        cells = [_cell(r[k], f).replace("|", "\\|") for k, _, f in columns]
        out.append("| " + " | ".join(cells) + " |")
    return "\n".join(out)
