"""The explorer's local web server: a Bokeh server on 127.0.0.1 with the page at ``/``.

Bokeh serves its JavaScript and CSS from the installed Python package (``/static/``), so the page works on
a machine without network access.
"""

from __future__ import annotations

import errno
import socket
import sys
from functools import partial

from ..errors import OptionError
from ._app import ExplorerOptions, make_document

__all__ = ["ADDRESS", "DEFAULT_PORT", "free_port", "make_server", "serve"]

#: The explorer binds the loopback interface only: it is a local tool, not a public service.
ADDRESS = "127.0.0.1"
DEFAULT_PORT = 5006


def free_port(address: str = ADDRESS) -> int:
    """A TCP port that is free on ``address`` now (for ``--port 0``)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((address, 0))
        return int(s.getsockname()[1])


def make_server(options: ExplorerOptions, port: int = DEFAULT_PORT, *, address: str = ADDRESS, io_loop=None):
    """A started-to-be Bokeh server with the explorer at ``/`` (call ``.start()`` and run its IO loop).

    Parameters
    ----------
    options : ExplorerOptions
    port : int
        0 for any free port.
    address : str
        Default 127.0.0.1.
    io_loop : tornado.ioloop.IOLoop, optional

    Returns
    -------
    server : bokeh.server.server.Server
    url : str

    Raises
    ------
    OptionError
        If the port cannot be listened on: in use by another program (the message suggests ``--port 0``), or
        not allowed (a port below 1024 without the rights).
    """
    from bokeh.application import Application
    from bokeh.application.handlers.function import FunctionHandler
    from bokeh.server.server import Server
    port = int(port) or free_port(address)
    _check_port(address, port)  # before Bokeh binds (Tornado leaves its socket open when the bind fails)
    app = Application(FunctionHandler(partial(make_document, options=options)))
    kwargs = {} if io_loop is None else {"io_loop": io_loop}
    try:
        server = Server({"/": app}, address=address, port=port, num_procs=1,
                        allow_websocket_origin=[f"{address}:{port}", f"localhost:{port}"], **kwargs)
    except OSError as exc:  # taken between the check and the bind
        raise _port_error(address, port, exc) from None
    return server, f"http://{address}:{port}/"


def _port_error(address: str, port: int, exc: OSError) -> OptionError:
    """The one-line error of a port that cannot be listened on."""
    if exc.errno == errno.EADDRINUSE:
        return OptionError(f"--port {port}: port {port} on {address} is already in use (another explorer or "
                           "program listens there); give another with --port P, or --port 0 for any free port")
    return OptionError(f"--port {port}: cannot listen on {address}:{port} ({exc.strerror}); give another port "
                       "with --port P, or --port 0 for any free port")


def _check_port(address: str, port: int) -> None:
    """An :class:`OptionError` unless ``port`` can be bound on ``address`` (as Tornado binds it: SO_REUSEADDR)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind((address, port))
        except OSError as exc:
            raise _port_error(address, port, exc) from None


def serve(options: ExplorerOptions, port: int = DEFAULT_PORT, *, show: bool = True, address: str = ADDRESS,
          stream=None) -> None:
    """Serve the explorer until interrupted, printing its URL; open it in the browser if ``show``.

    Parameters
    ----------
    options : ExplorerOptions
    port : int
        0 for any free port.
    show : bool
        Open the page in the default web browser.
    address : str
    stream : file, optional
        Where the URL line goes (default stdout).
    """
    server, url = make_server(options, port, address=address)
    server.start()
    out = sys.stdout if stream is None else stream
    print(f"vsmlab explore: serving {url} (press Ctrl-C to stop)", file=out, flush=True)
    if show:
        server.io_loop.add_callback(server.show, "/")
    try:
        server.io_loop.start()
    finally:
        server.stop()
