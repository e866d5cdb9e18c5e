"""The other half of the browser test's notebooks (see ``tests/test_browser.py``).

A module of its own, so that pytest-xdist's ``--dist loadscope`` gives it a worker, and
its module-scoped fixtures a JupyterLab server and a Chromium, of its own: the two
halves of the browser test run side by side.
"""

import pytest
from test_browser import HERE, NOTEBOOKS, browser, check_notebook, lab  # noqa: F401

pytestmark = pytest.mark.browser

#: Every notebook of the browser test that ``tests/test_browser.py`` does not open.
THERE = [nb for nb in NOTEBOOKS if nb not in HERE]


@pytest.mark.parametrize("notebook", THERE)
def test_widget_renders_and_responds(lab, browser, notebook, record_property):  # noqa: F811
    check_notebook(lab, browser, notebook, record_property)


def test_the_two_halves_open_every_notebook_once():
    assert sorted(HERE + THERE) == sorted(NOTEBOOKS) and not set(HERE) & set(THERE)
    assert len(THERE) == 4
