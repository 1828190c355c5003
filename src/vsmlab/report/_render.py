"""Markdown and HTML renderings of one report document, with the Jinja2 templates of ``templates/``.

``report.md.j2`` and ``report.html.j2`` each render a :class:`~vsmlab.report._document.Document` node by
node; neither knows which sections a report has, so the two files always have the same content.  The HTML
page is self-contained: ``report.css`` is inlined and the figures are embedded as base64 data URIs.
"""

from __future__ import annotations

import base64
import functools
from pathlib import Path

from jinja2 import Environment, PackageLoader, StrictUndefined, select_autoescape

from ._document import Document

__all__ = ["render_markdown", "render_html", "MARKDOWN_TEMPLATE", "HTML_TEMPLATE", "CSS_FILE", "md_escape"]

#: Template files (package data of :mod:`vsmlab.report`, folder ``templates``).
MARKDOWN_TEMPLATE = "report.md.j2"
HTML_TEMPLATE = "report.html.j2"
CSS_FILE = "report.css"


def md_escape(text: str) -> str:
    """Escape the characters that would change a Markdown table or emphasis: ``|``, ``*``, ``_``.

    The Markdown template's ``md`` filter.

    Parameters
    ----------
    text : str or object
        Any value; its ``str``.

    Returns
    -------
    str
    """
    return str(text).replace("|", "\\|").replace("*", "\\*").replace("_", "\\_")


def _data_uri(path) -> str:
    """The PNG file at ``path`` as a ``data:image/png;base64,...`` URI (no character in it needs escaping)."""
    return "data:image/png;base64," + base64.b64encode(Path(path).read_bytes()).decode("ascii")


@functools.lru_cache(maxsize=1)
def _environment() -> Environment:
    env = Environment(loader=PackageLoader("vsmlab.report", "templates"),
                      autoescape=select_autoescape(["html", "html.j2"]), undefined=StrictUndefined,
                      keep_trailing_newline=True)
    env.filters["md"] = md_escape
    env.filters["data_uri"] = _data_uri
    return env


def render_markdown(doc: Document) -> str:
    """The document as Markdown (``report.md``); figures are linked by file name.

    Parameters
    ----------
    doc : Document
        From :func:`vsmlab.report.build_document`.

    Returns
    -------
    str
        The text, ending with one newline.

    Raises
    ------
    jinja2.TemplateError
        If the packaged template is missing or broken (an installation problem).

    See Also
    --------
    render_html : the same document as HTML.
    """
    return _environment().get_template(MARKDOWN_TEMPLATE).render(doc=doc)


def render_html(doc: Document) -> str:
    """The document as one self-contained HTML page (``report.html``).

    The style sheet :data:`CSS_FILE` is inlined and every figure is embedded as a base64 data URI, so the
    page needs no other file and contains no link.

    Parameters
    ----------
    doc : Document
        From :func:`vsmlab.report.build_document`; its figure files must exist.

    Returns
    -------
    str
        The page, ending with one newline.

    Raises
    ------
    OSError
        If a figure file cannot be read.
    jinja2.TemplateError
        As for :func:`render_markdown`.

    See Also
    --------
    render_markdown : the same document as Markdown.
    """
    return _environment().get_template(HTML_TEMPLATE).render(doc=doc)
