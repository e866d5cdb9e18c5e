"""The other half of the browser test's notebooks (see ``tests/test_browser.py``).

A module of its own, so that pytest-xdist's ``--dist loadscope`` gives it a worker, and
its module-scoped fixtures a JupyterLab server and a Chromium, of its own: the two
halves of the browser test run side by side.
"""

import socket
from pathlib import Path

import pytest
import test_browser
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


#: a stand-in for ``jupyter lab`` in the port test: it answers /api/status on the
#: port of its ``--ServerApp.port=`` argument, or, as jupyter_server does with
#: ``port_retries = 0``, says the port is in use and exits
_STAND_IN = """
import http.server, sys
port = int(next(a for a in sys.argv if a.startswith("--ServerApp.port=")).split("=")[1])
class Status(http.server.BaseHTTPRequestHandler):
    def do_GET(self):
        self.send_response(200 if self.path == "/api/status" else 404)
        self.end_headers()
try:
    server = http.server.HTTPServer(("127.0.0.1", port), Status)
except OSError:
    print(f"[W ServerApp] The port {port} is already in use.", flush=True)
    sys.exit(1)
server.serve_forever()
"""


def test_a_server_whose_port_was_taken_starts_on_another(tmp_path, monkeypatch):
    """The port race of ``_start_lab``, made on purpose: the first port it is given is
    held by another socket; the server exits, and starts again on the next port."""
    jupyter_server = pytest.importorskip("jupyter_server.serverapp")
    # the message the retry looks for is jupyter_server's
    assert "The port %i is already in use." in Path(jupyter_server.__file__).read_text()
    script = tmp_path / "stand_in.py"
    script.write_text(_STAND_IN)
    monkeypatch.setattr(test_browser, "_LAB", (str(script),))
    with socket.socket() as held:
        held.bind(("127.0.0.1", 0))
        held.listen()
        taken = held.getsockname()[1]
        second = test_browser._free_port()
        given = [taken, second]
        monkeypatch.setattr(test_browser, "_free_port", lambda: given.pop(0))
        with open(tmp_path / "lab.log", "w") as log:
            proc, url = test_browser._start_lab("config.py", tmp_path, None, log,
                                                tmp_path / "lab.log")
        try:
            assert url == f"http://127.0.0.1:{second}" and not given  # both ports asked for
            assert proc.poll() is None                                 # and it serves
            assert f"port {taken} is already in use" in (tmp_path / "lab.log").read_text()
        finally:
            test_browser._stop(proc)


def test_a_server_that_fails_otherwise_is_reported_at_once(tmp_path, monkeypatch):
    script = tmp_path / "broken.py"
    script.write_text("print('no such extension'); raise SystemExit(1)\n")
    monkeypatch.setattr(test_browser, "_LAB", (str(script),))
    starts = []
    free = test_browser._free_port
    monkeypatch.setattr(test_browser, "_free_port", lambda: starts.append(1) or free())
    with open(tmp_path / "lab.log", "w") as log, \
            pytest.raises(RuntimeError, match="(?s)did not start.*no such extension"):
        test_browser._start_lab("config.py", tmp_path, None, log, tmp_path / "lab.log")
    assert len(starts) == 1
