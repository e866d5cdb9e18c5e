"""The results table, in the README (the scorecard's headline) and in the book's
reproduction report (``docs/reproduction.md``), is checked against a fresh reproduction."""

import re
from pathlib import Path

import pytest

from p3rlib.p3r.simulation import simulate
from p3rlib.studies.events import event_times
from p3rlib.studies.fit import fit_reconstruction, reported

ROOT = Path(__file__).resolve().parent.parent


#: the pages that give the table, under a heading "## What reproduces..."
PAGES = ("README.md", "docs/reproduction.md")


def _table(page):
    text = (ROOT / page).read_text(encoding="utf-8")
    section = text.split("## What reproduces", 1)[1].split("\n\n", 3)
    section = next(block for block in section if block.lstrip().startswith("| quantity |"))
    rows = {}
    for line in section.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 3 and cells[0] not in ("quantity", "---"):
            rows[cells[0]] = (cells[1], cells[2])
    return rows


def _numbers(cell):
    return [float(x) for x in re.findall(r"-?\d+\.?\d*", cell)]


@pytest.fixture(scope="module")
def runs():
    fit = fit_reconstruction(progress=False)
    return fit, simulate(fit.scenario, "abrupt"), simulate(fit.scenario, "smooth")


@pytest.mark.parametrize("page", PAGES)
def test_readme_event_times_match_a_fresh_run(runs, page):
    _, _, smooth = runs
    rows = _table(page)
    assert len(rows) == 6, rows
    ev = event_times(smooth)
    rep = reported()["event_times_s"]
    for label, key in (("input transition starts", "input_transition"),
                       ("avoid collision starts", "avoid_collision"),
                       ("output transition starts", "output_transition"),
                       ("monitoring resumes", "monitoring_again")):
        paper, ours = rows[label]
        assert _numbers(paper) == [rep[key]]
        assert _numbers(ours)[0] == pytest.approx(ev[key], abs=5e-4)


@pytest.mark.parametrize("page", PAGES)
def test_readme_abrupt_peak_matches_a_fresh_run(runs, page):
    import numpy as np
    _, abrupt, _ = runs
    paper, ours = _table(page)["abrupt peak of the pr acceleration"]
    rep = reported()["abrupt_peak_pr_acceleration"]
    assert _numbers(paper) == [rep["value_m_s2"], rep["time_s"]]
    a = np.abs(abrupt.column("pr", "qdd"))
    value, time = _numbers(ours)
    assert value == pytest.approx(a.max(), abs=0.05)
    assert time == pytest.approx(abrupt.t[a.argmax()], abs=5e-4)


@pytest.mark.parametrize("page", PAGES)
def test_readme_held_clearance_matches_a_fresh_run(runs, page):
    import numpy as np
    _, _, smooth = runs
    _, ours = _table(page)["clearance held during avoid collision"]
    held = smooth.column("pr")[smooth.condition == "avoid_collision"]
    assert _numbers(ours)[0] == pytest.approx(float(np.median(held)), abs=5e-4)


@pytest.mark.parametrize("page", PAGES)
def test_readme_fit_residual_claim(runs, page):
    fit, _, _ = runs
    assert "residuals below 1e-9 s" in (ROOT / page).read_text(encoding="utf-8")
    assert max(abs(v) for v in fit.residuals.values()) < 1e-9
