"""The explorer's server for the tests: ``vsmlab explore --port 0 --no-browser`` in a child process."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import tempfile
import threading

import pytest


class ExplorerServer:
    """A running ``vsmlab explore``: its URL, the line it printed, and its process (stopped by :meth:`stop`)."""

    def __init__(self, *args, timeout: float = 60.0):
        env = dict(os.environ, PYTHONUNBUFFERED="1")
        # the server's log (a line per request) goes to a file: a full pipe would block the server
        self.log = tempfile.TemporaryFile(mode="w+")
        self.proc = subprocess.Popen([sys.executable, "-m", "vsmlab.cli", "explore", "--port", "0", "--no-browser",
                                      *map(str, args)], stdout=subprocess.PIPE, stderr=self.log, text=True, env=env)
        self.line = ""
        got = threading.Event()

        def read():
            self.line = self.proc.stdout.readline()
            got.set()

        threading.Thread(target=read, daemon=True).start()
        if not got.wait(timeout) or not self.line:
            err = self.stop()
            raise RuntimeError(f"vsmlab explore printed no URL within {timeout:.0f} s: {err[-2000:]}")
        found = re.search(r"(http://127\.0\.0\.1:\d+/)", self.line)
        if not found:
            self.stop()
            raise RuntimeError(f"no URL in {self.line!r}")
        self.url = found.group(1)

    def stop(self) -> str:
        """Stop the server (this test's own child process) and return what it wrote on stderr."""
        if self.log.closed:
            return ""
        if self.proc.poll() is None:
            self.proc.terminate()
        try:
            self.proc.communicate(timeout=10)  # reads and closes stdout
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.communicate(timeout=10)
        self.log.seek(0)
        err = self.log.read()
        self.log.close()
        return err


@pytest.fixture
def explorer_server():
    """``explorer_server(*args)``: start ``vsmlab explore`` with extra arguments; stopped after the test."""
    pytest.importorskip("bokeh", reason="vsmlab explore needs Bokeh: pip install 'vsmlab[explore]'")
    servers = []

    def start(*args):
        servers.append(ExplorerServer(*args))
        return servers[-1]

    yield start
    for s in servers:
        s.stop()
