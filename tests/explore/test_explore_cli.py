"""``vsmlab explore`` on the command line: it starts, prints its URL, serves the page from the local package
(no CDN), says in one line what is missing or wrong, and its --help stays light."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
import urllib.request

import pytest


def test_explore_starts_and_serves_the_page_with_local_resources(explorer_server):
    server = explorer_server("3R^RR", "--geometry", "0.5,0.3,0.5")
    assert server.line.startswith("vsmlab explore: serving http://127.0.0.1:")
    with urllib.request.urlopen(server.url, timeout=30) as resp:
        assert resp.status == 200
        page = resp.read().decode()
    assert "/static/js/bokeh.min.js" in page and "cdn." not in page
    with urllib.request.urlopen(server.url.rstrip("/") + "/static/js/bokeh.min.js", timeout=30) as resp:
        assert resp.status == 200 and len(resp.read()) > 100_000


def test_a_missing_extra_is_one_line(run_cli, monkeypatch):
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "bokeh" else real(name, *a))
    status, out, err = run_cli("explore", "--no-browser")
    assert status == 2 and err == 'vsmlab: error: vsmlab explore needs Bokeh: pip install "vsmlab[explore]"\n'


@pytest.mark.parametrize("argv, message", [
    (["4RRR"], "did you mean"),
    (["--port", "70000"], "--port 70000 must be in [0, 65535]"),
    (["3R^RR", "--geometry", "0.5,-1,0.5"], "l=-1 must be positive"),
    (["3R^RR", "--solution", "1-3-1"], "solution"),
    (["3R^RR", "--quantity", "nope"], "unknown quantity 'nope'"),
])
def test_bad_options_fail_before_the_server_starts(run_cli, argv, message):
    pytest.importorskip("bokeh")
    status, out, err = run_cli("explore", "--no-browser", *argv)
    assert status == 2 and message in err and err.count("\n") == 1 and out == ""


def test_a_mechanism_with_a_platform_is_refused_in_one_line(run_cli, examples_dir):
    pytest.importorskip("bokeh")
    path = examples_dir / "3RhRR-platform.toml"
    status, out, err = run_cli("explore", "--no-browser", "--mechanism", path)
    assert status == 2 and "has a platform (3 degrees of freedom)" in err and err.count("\n") == 1


def test_explore_help_imports_neither_bokeh_nor_numpy():
    code = ("import contextlib, io, sys\nfrom vsmlab.cli import main\n"
            "with contextlib.redirect_stdout(io.StringIO()) as out:\n"
            "    try:\n        main(['explore', '--help'])\n    except SystemExit:\n        pass\n"
            "assert '--no-browser' in out.getvalue()\n"
            "print(sorted(m for m in ('bokeh', 'numpy', 'tornado') if m in sys.modules))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "[]"


def test_a_port_in_use_is_one_line_suggesting_port_0(run_cli):
    pytest.importorskip("bokeh")
    import socket
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen(1)
        port = busy.getsockname()[1]
        status, out, err = run_cli("explore", "3R^RR", "--no-browser", "--port", port)
    assert status == 2 and out == "" and err.count("\n") == 1
    assert err.startswith(f"vsmlab: error: --port {port}: port {port} on 127.0.0.1 is already in use")
    assert "--port 0" in err and "internal error" not in err
