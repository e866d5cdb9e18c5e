"""The headless Chromium of the browser tests (``test_browser.py``, ``test_book.py``).

Debian's own binaries are used, found on the PATH; Playwright's browser download never
is. The headless shell comes first: it is Chromium's engine (Blink and V8, the pages
render as in the browser) without the browser's windowing and GPU processes, the build
Playwright itself runs for headless tests, and the browser test takes about 9 % less
CPU under it than under the full browser. ``.ci/run`` installs it; the full browser
works too.
"""

from __future__ import annotations

import os
import shutil

import pytest

#: Debian's binaries, in order of preference (``apt-get install chromium-headless-shell``,
#: or ``chromium``).
NAMES = ("chromium-headless-shell", "chromium", "chromium-browser")

#: The command-line switches of every launch: no sandbox (CI runs as root), no GPU, and
#: nothing that would reach the network.
ARGS = ["--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
        "--disable-background-networking", "--disable-component-update", "--disable-sync",
        "--no-first-run"]


def find() -> str:
    """The first of :data:`NAMES` on the PATH, as a path ("" when there is none)."""
    return next((path for path in map(shutil.which, NAMES) if path), "")


def require(what: str) -> str:
    """The Chromium to launch for ``what``; else a skip, or under CI a failure, naming
    what is missing (Chromium, the playwright package, or both)."""
    found, missing = find(), []
    if not found:
        missing.append(f"Chromium (none of {', '.join(NAMES)} on the PATH; Debian: "
                       f"apt-get install {NAMES[0]})")
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        missing.append("the playwright package")
    if missing:
        msg = f"{what} needs {' and '.join(missing)}"
        if os.environ.get("CI"):
            pytest.fail(msg + " (CI must install them: see .ci/run)")
        pytest.skip(msg)
    return found
