"""Repair submissions before ``nbgrader autograde`` sees them (``course.py collect``).

nbgrader errors on a submission (0 points, exit status 1) when the notebook has
another name, when a solution cell was copied (two cells with one grade id, or
two cells with one cell id) or when the cells were pasted into a fresh notebook
without nbgrader's metadata. :func:`repair` fixes each of these in place, from
the release, and says what it did:

* the one notebook of the folder with another name (``ex04... (1).ipynb``) is
  renamed to the expected name (with several, the most recent one is used);
* of several cells with one grade id, the last one keeps it (the others keep
  their code but lose the metadata); duplicate cell ids are renewed;
* a missing answer cell is found by what it defines: the last code cell that
  defines the release's function(s) of that cell gets the release's metadata;
* a notebook without any of nbgrader's metadata is rebuilt as the release, with
  the student's cells in the place of the answer cells they define, and their
  other code cells after the answer cells.
"""

from __future__ import annotations

import ast
import copy
import json
import uuid
from pathlib import Path

import nbformat


def _meta(cell) -> dict:
    return cell.get("metadata", {}).get("nbgrader", {}) or {}


def _defines(source: str) -> set[str]:
    try:
        tree = ast.parse(source)
    except SyntaxError:
        return set()
    return {n.name for n in tree.body if isinstance(n, (ast.FunctionDef, ast.ClassDef))}


def _answer_names(release) -> dict[str, set[str]]:
    return {_meta(c)["grade_id"]: _defines(c.source) for c in release.cells
            if _meta(c).get("solution")}


def _rename(folder: Path, expected: list[str], notes: list[str]) -> None:
    for name in expected:
        if (folder / name).exists():
            continue
        others = sorted((p for p in folder.glob("*.ipynb") if p.name not in expected),
                        key=lambda p: p.stat().st_mtime)
        if others:
            others[-1].rename(folder / name)
            notes.append(f"renamed {others[-1].name!r} to {name!r}")


def _rebuild(nb, release, notes: list[str]):
    """The release with the student's cells in it (for a notebook without metadata)."""
    answers = _answer_names(release)
    code = [c for c in nb.cells if c.cell_type == "code" and c.source.strip()]
    placed: dict[str, object] = {}
    for grade_id, names in answers.items():
        for cell in code:
            if names and names <= _defines(cell.source):
                placed[grade_id] = cell
    given = {c.source.strip() for c in release.cells}   # the release's own cells, pasted
    rest = [c for c in code if all(c is not p for p in placed.values())
            and c.source.strip() not in given]
    out = copy.deepcopy(release)
    last = max((i for i, c in enumerate(out.cells) if _meta(c).get("solution")), default=-1)
    for cell in out.cells:
        grade_id = _meta(cell).get("grade_id")
        if _meta(cell).get("solution") and grade_id in placed:
            cell.source = placed[grade_id].source
    extra = [nbformat.v4.new_code_cell(c.source) for c in rest]
    out.cells[last + 1:last + 1] = extra
    notes.append(f"rebuilt from the release: {len(placed)} of {len(answers)} answer cells "
                 f"found by the functions they define, {len(extra)} other code cells kept")
    return out


def repair_notebook(nb, release, notes: list[str]):
    """``nb`` with its nbgrader metadata repaired against ``release`` (see the module)."""
    if not any(_meta(c) for c in nb.cells):
        return _rebuild(nb, release, notes)
    seen_ids: set[str] = set()
    for i, cell in enumerate(nb.cells):
        if cell.get("id") and cell["id"] in seen_ids:
            cell["id"] = uuid.uuid4().hex[:8]
            notes.append(f"cell {i + 1} had the cell id of an earlier cell: renewed")
        seen_ids.add(cell.get("id"))
    last_of: dict[str, int] = {}
    for i, cell in enumerate(nb.cells):
        if _meta(cell).get("grade_id"):
            last_of[_meta(cell)["grade_id"]] = i
    for i, cell in enumerate(nb.cells):
        grade_id = _meta(cell).get("grade_id")
        if grade_id and last_of[grade_id] != i:
            cell.metadata.pop("nbgrader")
            notes.append(f"cell {i + 1} repeated the cell {grade_id!r}: the last one is "
                         "graded, this one kept as an ordinary cell")
    present = {_meta(c).get("grade_id") for c in nb.cells}
    by_id = {_meta(c).get("grade_id"): c for c in release.cells if _meta(c)}
    for grade_id, names in _answer_names(release).items():
        if grade_id in present or not names:
            continue
        found = [c for c in nb.cells if c.cell_type == "code" and not _meta(c)
                 and names <= _defines(c.source)]
        if found:
            found[-1].metadata["nbgrader"] = copy.deepcopy(by_id[grade_id].metadata.nbgrader)
            notes.append(f"the answer cell {grade_id!r} had lost its metadata: found by "
                         f"what it defines ({', '.join(sorted(names))})")
    return nb


def repair(course: Path, assignment: str, student: str) -> list[str]:
    """Repair ``submitted/<student>/<assignment>/`` in place; what was done, one line each."""
    folder = course / "submitted" / student / assignment
    notes: list[str] = []
    releases = sorted((course / "release" / assignment).glob("*.ipynb"))
    _rename(folder, [p.name for p in releases], notes)
    for path in releases:
        target = folder / path.name
        if not target.exists():
            notes.append(f"no notebook {path.name!r} in the submission")
            continue
        try:
            nb = nbformat.read(target, 4)
        except (json.JSONDecodeError, nbformat.reader.NotJSONError, KeyError, ValueError) as e:
            notes.append(f"{path.name} cannot be read as a notebook ({type(e).__name__})")
            continue
        before = len(notes)
        repaired = repair_notebook(nb, nbformat.read(path, 4), notes)
        if len(notes) > before:
            nbformat.write(repaired, target)
    return notes
