"""Sphinx configuration of the vsmlab documentation (``make docs``).

The site builds offline: no intersphinx, MathJax from the ``sphinx-mathjax-offline`` package (copied into
``_static/mathjax``), the theme's fonts and scripts from the installed ``pydata-sphinx-theme``.

Three small local extensions live at the end of this file (``setup``):

- ``.. vsmlab-api:: vsmlab.model`` documents every name of a facade's ``__all__`` from its docstring, so the
  API reference follows the code and cannot drift.  A name exported by several facades is documented once,
  where it is defined (the subpackage of its ``__module__``; a constant: the lowest layer that exports it),
  and the other facades link to it.
- ``.. vsmlab-run:: vsmlab point ...`` runs a command of the installed ``vsmlab`` when the site is built and
  shows its output (the build fails if it fails, unless ``:returncode:`` says which status is expected).
- A check of every internal link of the built HTML (``href``/``src`` to a file of the site, and its
  ``#anchor``), run when the HTML build finishes; a broken link is a warning, so ``-W`` fails the build.
"""

from __future__ import annotations

import functools
import html.parser
import importlib
import inspect
import os
import re
import shlex
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from urllib.parse import unquote, urlsplit

import matplotlib

matplotlib.use("Agg")

import vsmlab  # noqa: E402  (the installed package: make docs builds it from the source tree's editable install)

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent

# -- project ---------------------------------------------------------------------------------------------------
project = "vsmlab"
author = "vsmlab developers"
copyright = "vsmlab developers, BSD-3-Clause"
release = vsmlab.__version__
version = release

# -- extensions ------------------------------------------------------------------------------------------------
extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.doctest",
    "sphinx.ext.mathjax",
    "sphinx-mathjax-offline",  # MathJax 3 shipped in the Python package: equations render without a network
    "numpydoc",
    "matplotlib.sphinxext.plot_directive",
    "sphinx_gallery.gen_gallery",
    "myst_parser",
    "sphinx_copybutton",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "gallery/*.ipynb", "gallery/*.py", "gallery/*.zip", "gallery/*.json",
                    "gallery/*.md5", "gallery/*.codeobj.json", "Thumbs.db", ".DS_Store"]
templates_path = ["_templates"]
html_static_path = ["_static"]
default_role = "code"  # `text` as in the SPEC and README: literal text
pygments_style = "sphinx"
mathjax_path = "mathjax/tex-chtml.js"  # the copy of sphinx-mathjax-offline, relative to _static
# offline: no intersphinx inventories are fetched (the extension is not loaded)

# -- autodoc / numpydoc ----------------------------------------------------------------------------------------
autodoc_default_options = {"member-order": "bysource"}
autodoc_typehints = "none"  # the signatures show the parameters; numpydoc's Parameters section their types
autodoc_preserve_defaults = True
autosummary_generate = False
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_attributes_as_param_list = True
numpydoc_xref_param_type = False

# -- doctest (the user guide's ``.. doctest::`` blocks; make docs runs ``-b doctest``) --------------------------
doctest_global_setup = f"""
import os
os.chdir({str(ROOT)!r})  # paths such as examples/3RhRR.toml are the repository's, as in the README
import numpy as np
import vsmlab
np.set_printoptions(precision=4, suppress=True)
"""
doctest_test_doctest_blocks = ""  # only the guide's explicit doctest blocks: the docstrings' run in make test

# -- plot directive (the user guide's figures, executed at build time) ------------------------------------------
plot_include_source = True
plot_html_show_source_link = False
plot_html_show_formats = False
plot_formats = [("png", 110)]
plot_rcparams = {"figure.dpi": 110, "savefig.bbox": "tight"}
plot_pre_code = "import numpy as np\nimport matplotlib.pyplot as plt\nimport vsmlab\n"
plot_working_directory = str(ROOT)  # so that examples/... paths work as they do from the repository

# -- sphinx-gallery ---------------------------------------------------------------------------------------------
#: The gallery's order, from the paper to vsmlab's extensions; a script not listed comes last, by name.
GALLERY_ORDER = ("plot_design_overview.py", "plot_figure4.py", "plot_table1.py", "plot_sv_map_ellipses.py",
                 "plot_spring_laws.py", "plot_custom_mechanism.py", "plot_loaded_map.py", "plot_kdir_map.py",
                 "plot_reachable_ellipses.py", "plot_preload_path.py", "plot_platform_orientation.py",
                 "plot_sweep.py")


class GalleryOrder:
    """sphinx-gallery's sort key (given by name, ``conf.GalleryOrder``, so the configuration stays picklable)."""

    def __init__(self, src_dir):
        self.src_dir = src_dir

    def __call__(self, filename):
        name = os.path.basename(filename)
        return (GALLERY_ORDER.index(name), "") if name in GALLERY_ORDER else (len(GALLERY_ORDER), name)


sys.path.insert(0, str(DOCS))  # so that sphinx-gallery can import conf.GalleryOrder
sphinx_gallery_conf = {
    "examples_dirs": str(ROOT / "examples" / "gallery"),
    "gallery_dirs": "gallery",
    "filename_pattern": r"/plot_",
    "within_subsection_order": "conf.GalleryOrder",  # from the paper to the extensions (below)
    "download_all_examples": False,
    "abort_on_example_error": True,
    "only_warn_on_example_error": False,
    "remove_config_comments": True,
    "show_memory": False,
    "image_scrapers": ("matplotlib",),
    "matplotlib_animations": False,
    "reference_url": {"vsmlab": None},  # code links to this site's API pages, resolved locally
    "capture_repr": (),
    "promote_jupyter_magic": False,
    "show_signature": False,
    "default_thumb_file": None,
    "write_computation_times": False,  # its page would load jQuery and DataTables from a CDN
}

# -- MyST (docs/SPEC.md and docs/ARCHITECTURE.md, included as they are) ----------------------------------------
myst_enable_extensions = ["dollarmath", "amsmath"]
myst_heading_anchors = 3

# -- HTML ------------------------------------------------------------------------------------------------------
html_theme = "pydata_sphinx_theme"
html_title = f"vsmlab {release}"
html_css_files = ["vsmlab.css"]
html_show_sourcelink = False
html_copy_source = False
html_last_updated_fmt = None
html_theme_options = {
    "navbar_align": "left",
    "navbar_end": ["theme-switcher", "navbar-icon-links"],
    "icon_links": [],
    "show_toc_level": 2,
    "navigation_depth": 3,
    "show_nav_level": 1,
    "header_links_before_dropdown": 6,
    "secondary_sidebar_items": ["page-toc"],
    "footer_start": ["copyright"],
    "footer_end": ["sphinx-version"],
    "use_edit_page_button": False,
    "check_switcher": False,
    "pygments_light_style": "friendly",
    "pygments_dark_style": "monokai",
}
html_sidebars = {"index": [], "gallery/index": [], "api/cli": ["sidebar-nav-bs"]}
html_context = {"default_mode": "light"}

# ==============================================================================================================
# Local extension 1: the API reference from the facades' __all__
# ==============================================================================================================
#: The documented facades, in the order of the layers from the bottom up (a constant exported by several is
#: documented in the first).
_LAYER_ORDER = ("errors", "model", "analysis", "io", "viz", "sweeps", "synthesis", "report", "explore", "cli")
#: Every public subpackage of the source tree (a folder with ``__init__.py`` whose name has no leading
#: underscore) and ``vsmlab.errors``: a new subpackage is picked up, and the build fails until it has its page
#: ``docs/api/NAME.rst`` (see ``_check_api_pages``).
_FOUND = sorted(p.parent.name for p in (Path(vsmlab.__file__).parent).glob("*/__init__.py")
                if not p.parent.name.startswith("_"))
API_PACKAGES = tuple(f"vsmlab.{n}" for n in (*_LAYER_ORDER, *(n for n in _FOUND if n not in _LAYER_ORDER))
                     if n == "errors" or n in _FOUND)


def _kind(obj) -> str:
    if inspect.isclass(obj):
        return "exception" if issubclass(obj, BaseException) else "class"
    if inspect.isfunction(obj) or inspect.isbuiltin(obj) or callable(obj) and hasattr(obj, "__wrapped__"):
        return "function"
    if callable(obj) and not isinstance(obj, (dict, list, tuple, str, frozenset, set)):
        return "function"
    return "data"


def _home_package(obj) -> str | None:
    """The documented facade that defines ``obj`` (from ``__module__``), or None for a constant."""
    mod = getattr(obj, "__module__", None) if _kind(obj) != "data" else None
    if not mod:
        return None
    for pkg in API_PACKAGES:
        if mod == pkg or mod.startswith(pkg + "."):
            return pkg
    return None


@functools.lru_cache(maxsize=1)
def api_index() -> dict:
    """``{(package, name): owner_package}`` for every name of every facade's ``__all__``."""
    facades = {pkg: importlib.import_module(pkg) for pkg in API_PACKAGES}
    owners = {}
    first_data = {}  # id of a constant object -> first package (in layer order) exporting it under that name
    for pkg, mod in facades.items():
        for name in mod.__all__:
            obj = getattr(mod, name)
            home = _home_package(obj)
            if home is not None and name in facades[home].__all__ and getattr(facades[home], name) is obj:
                owners[pkg, name] = home
            else:
                owners[pkg, name] = first_data.setdefault((name, id(obj)), pkg)
    return owners


def _attr_doc(obj_name: str, pkg: str) -> list[str]:
    """The ``#:`` comment of a module-level constant, from the private module of ``pkg`` that defines it."""
    from sphinx.pycode import ModuleAnalyzer
    mod = importlib.import_module(pkg)
    candidates = [pkg]
    base = Path(mod.__file__).parent if mod.__file__.endswith("__init__.py") else None
    if base is not None:
        candidates += [f"{pkg}.{p.stem}" for p in sorted(base.glob("_*.py")) if p.stem != "__init__"]
    candidates += ["vsmlab._constants", "vsmlab._shared"]
    for modname in candidates:
        try:
            docs = ModuleAnalyzer.for_module(modname).find_attr_docs()
        except Exception:  # noqa: BLE001  a module without source: no comment there
            continue
        if ("", obj_name) in docs:
            return [line for line in docs["", obj_name] if line is not None]
    return []


def first_sentence(doc: str | None) -> str:
    """The first sentence of a docstring's first paragraph, on one line; a period inside ````literal```` or
    after ``e.g``, ``i.e``, ``Fig``, ``cf`` or ``vs`` does not end it (autosummary's rule would cut ````{y : y . d}```` in two)."""
    para = (doc or "").strip().split("\n\n")[0]
    para = " ".join(line.strip() for line in para.splitlines())
    pieces = para.split("``")
    done = []
    for i, piece in enumerate(pieces):
        if i % 2 == 0:
            m = re.search(r"(?<!e\.g)(?<!i\.e)(?<!Fig)(?<!\bcf)(?<!\bvs)\.(\s|$)", piece)
            if m:
                done.append(piece[:m.start() + 1])
                return "``".join(done)
        done.append(piece)
    return "``".join(done)


def _value_text(obj) -> str:
    text = repr(obj)
    text = re.sub(r"\s+", " ", text)
    return text if len(text) <= 90 else text[:86] + " ..."


def api_rst(pkg: str) -> list[str]:
    """The reST of one facade's page: its docstring, a summary table and every name it owns."""
    owners = api_index()
    mod = importlib.import_module(pkg)
    own = [n for n in mod.__all__ if owners[pkg, n] == pkg]
    elsewhere = [n for n in mod.__all__ if owners[pkg, n] != pkg]
    groups = {"function": [], "class": [], "exception": [], "data": []}
    for name in own:
        groups[_kind(getattr(mod, name))].append(name)
    out = [f".. automodule:: {pkg}", "   :no-members:", ""]
    titles = {"function": "Functions", "class": "Classes", "exception": "Exceptions", "data": "Constants"}
    out += ["Summary", "-------", "", ".. list-table::", "   :widths: 30 70", "   :class: vsmlab-summary", ""]
    for kind in groups:
        for n in groups[kind]:
            obj = getattr(mod, n)
            doc = " ".join(_attr_doc(n, pkg)) if kind == "data" else inspect.getdoc(obj)
            out += [f"   * - :py:obj:`{n} <{pkg}.{n}>`", f"     - {first_sentence(doc)}"]
    out += [""]
    if elsewhere:
        out += ["Also exported here (documented where they are defined): "
                + ", ".join(f":py:obj:`{n} <{owners[pkg, n]}.{n}>`" for n in elsewhere) + ".", ""]
    for kind, names in groups.items():
        if not names:
            continue
        out += [titles[kind], "-" * len(titles[kind]), ""]
        for name in names:
            obj = getattr(mod, name)
            if kind == "function":
                out += [f".. autofunction:: {pkg}.{name}", ""]
            elif kind in ("class", "exception"):
                out += [f".. autoclass:: {pkg}.{name}", "   :members:", "   :show-inheritance:", ""]
            else:
                out += [f".. py:data:: {pkg}.{name}", f"   :value: {_value_text(obj)}", ""]
                out += ["   " + line if line else "" for line in _attr_doc(name, pkg)] + [""]
    return out


def top_level_rst() -> list[str]:
    """The page of ``vsmlab`` itself: its docstring and every name of its ``__all__``, linked to its home."""
    owners = api_index()
    out = [".. automodule:: vsmlab", "   :no-members:", "",
           "Names of ``vsmlab``", "-------------------", "",
           "``vsmlab.__all__``: each is the same object as in the subpackage where it is documented.", "",
           ".. list-table::", "   :header-rows: 1", "   :widths: 30 70", "", "   * - name", "     - summary"]
    for name in vsmlab.__all__:
        obj = getattr(vsmlab, name)
        if name == "__version__":
            out += ["   * - ``vsmlab.__version__``", f"     - The installed version (``{obj}``)."]
            continue
        home = next((owners[pkg, name] for pkg in API_PACKAGES if (pkg, name) in owners
                     and getattr(importlib.import_module(pkg), name) is obj), None)
        if home is None:
            raise RuntimeError(f"vsmlab.{name} is exported by no documented subpackage")
        doc = inspect.getdoc(obj) if _kind(obj) != "data" else " ".join(_attr_doc(name, home))
        summary = first_sentence(doc)
        out += [f"   * - :py:obj:`{name} <{home}.{name}>`", f"     - {summary}"]
    return out + [""]


def _directive_classes():
    from docutils import nodes
    from docutils.parsers.rst import directives
    from docutils.statemachine import StringList
    from sphinx.util.docutils import SphinxDirective
    from sphinx.util.nodes import nested_parse_with_titles

    class VsmlabApi(SphinxDirective):
        """``.. vsmlab-api:: vsmlab.model`` (or ``vsmlab``): the reference of a facade, from its ``__all__``."""

        required_arguments = 1

        def run(self):
            pkg = self.arguments[0]
            lines = top_level_rst() if pkg == "vsmlab" else api_rst(pkg)
            for mod in ("vsmlab", *API_PACKAGES):
                m = importlib.import_module(mod)
                if getattr(m, "__file__", None):
                    self.env.note_dependency(m.__file__)
            node = nodes.section() if False else nodes.container()
            nested_parse_with_titles(self.state, StringList(lines, source=f"<vsmlab-api {pkg}>"), node)
            return node.children

    class VsmlabRun(SphinxDirective):
        """``.. vsmlab-run:: vsmlab point ...``: run the command at build time and show it with its output.

        One command per line (the argument's lines, then the content's), run in order in one fresh temporary
        folder holding a link to the repository's ``examples/``, so that files are found by the paths a user
        types in the repository, a later command sees what an earlier one wrote, and nothing is left behind.
        Options: ``:returncode: N`` (the exit status expected, default 0), ``:stderr:`` (show stderr too),
        ``:lines: N`` (show at most the first N lines of output, then ``...``), ``:copy: _static/a.csv ...``
        (files of ``docs/`` copied into the folder first, by their base name).
        """

        required_arguments = 1
        final_argument_whitespace = True
        has_content = True
        option_spec = {"returncode": directives.nonnegative_int, "stderr": directives.flag,
                       "lines": directives.positive_int, "copy": directives.unchanged}

        def run(self):
            # one command per line: the argument's lines, then the content's; all in one folder, in order
            commands = [c.strip() for c in "\n".join([*self.arguments, *self.content]).split("\n") if c.strip()]
            shown = []
            with tempfile.TemporaryDirectory(prefix="vsmlab-docs-") as tmp:
                os.symlink(ROOT / "examples", Path(tmp) / "examples")
                for name in self.options.get("copy", "").split():  # files of docs/ the commands read
                    (Path(tmp) / Path(name).name).write_bytes((DOCS / name).read_bytes())
                    self.env.note_dependency(str(DOCS / name))
                for command in commands:
                    argv = shlex.split(command)
                    if argv[0] == "vsmlab":
                        argv[0] = str(Path(sys.executable).with_name("vsmlab"))
                    env = dict(os.environ, COLUMNS="110", PYTHONWARNINGS="ignore")
                    t0 = time.perf_counter()
                    proc = subprocess.run(argv, cwd=tmp, capture_output=True, text=True, timeout=600, env=env,
                                          stdin=subprocess.DEVNULL)
                    seconds = time.perf_counter() - t0
                    expected = self.options.get("returncode", 0)
                    if proc.returncode != expected:
                        raise self.error(f"vsmlab-run: {command!r} exited {proc.returncode} (expected "
                                         f"{expected}):\n{proc.stderr[-2000:]}")
                    out = proc.stdout + (proc.stderr if "stderr" in self.options else "")
                    text = out.rstrip("\n").split("\n") if out.strip() else []
                    limit = self.options.get("lines")
                    if limit and len(text) > limit:
                        text = text[:limit] + ["..."]
                    shown += [f"$ {command}", *text]
                    self.env.app.vsmlab_run_seconds = getattr(self.env.app, "vsmlab_run_seconds", 0.0) + seconds
            block = nodes.literal_block("\n".join(shown), "\n".join(shown))
            block["language"] = "console"
            return [block]

    class VsmlabCli(SphinxDirective):
        """``.. vsmlab-cli::``: every command and option of :func:`vsmlab.cli.build_parser`, walked at build time.

        Help texts are shown as the program prints them (plain text, never parsed as reST: a ``|x|`` or ``*`` in
        a help string stays what it is), each command with its usage line and its options.
        """

        def run(self):
            from vsmlab.cli import build_parser
            self.env.note_dependency(importlib.import_module("vsmlab.cli._main").__file__)
            return _cli_nodes(build_parser(), "vsmlab", None, self.env)

    return VsmlabApi, VsmlabRun, VsmlabCli


def _cli_nodes(parser, prog: str, summary: str | None, env) -> list:
    """A section for ``prog`` (its summary, description, usage and options), then one per sub-command."""
    import argparse

    from docutils import nodes

    ident = "cli-" + re.sub(r"[^a-z0-9]+", "-", prog.lower()).strip("-")
    section = nodes.section(ids=[ident], names=[nodes.fully_normalize_name(prog)])
    title = nodes.title("", "")
    title += nodes.literal(prog, prog)
    section += title
    if summary:
        section += nodes.paragraph("", "", nodes.emphasis(summary, summary))
    for para in (parser.description or "").split("\n\n"):
        if para.strip():
            section += nodes.paragraph(para, " ".join(para.split()))
    formatter = parser._get_formatter()
    usage = parser.format_usage().strip()
    block = nodes.literal_block(usage, usage)
    block["language"] = "none"
    section += block
    subparsers = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    for group in parser._action_groups:
        actions = [a for a in group._group_actions
                   if a.help is not argparse.SUPPRESS and not isinstance(a, argparse._SubParsersAction)]
        if not actions:
            continue
        rubric = "positional arguments" if group.title == "positional arguments" else (group.title or "options")
        section += nodes.rubric(rubric, rubric)
        dl = nodes.definition_list(classes=["vsmlab-cli-options"])
        for action in actions:
            if action.option_strings:
                args = formatter._format_args(action, formatter._get_default_metavar_for_optional(action)) \
                    if action.nargs != 0 else ""
                term_text = ", ".join(action.option_strings) + (f" {args}" if args else "")
            else:
                term_text = formatter._get_default_metavar_for_positional(action) if action.metavar is None \
                    else (action.metavar if isinstance(action.metavar, str) else " ".join(action.metavar))
            help_text = formatter._expand_help(action) if action.help else ""
            item = nodes.definition_list_item()
            item += nodes.term("", "", nodes.literal(term_text, term_text))
            definition = nodes.definition()
            definition += nodes.paragraph(help_text, " ".join(help_text.split()))
            item += definition
            dl += item
        section += dl
    if parser.epilog:
        block = nodes.literal_block(parser.epilog, parser.epilog)
        block["language"] = "none"
        section += block
    out = [section]
    for sub in subparsers:
        helps = {ca.dest: ca.help for ca in sub._choices_actions}
        for name, child in sub.choices.items():
            if name not in helps:  # an alias
                continue
            section.extend(_cli_nodes(child, f"{prog} {name}", helps[name], env))
    return out


# ==============================================================================================================
# Local extension 2: every internal link of the built HTML points to a file and an anchor that exist
# ==============================================================================================================
class _Links(html.parser.HTMLParser):
    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.links, self.ids = [], set()

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        for key in ("id", "name"):
            if a.get(key):
                self.ids.add(a[key])
        for key in ("href", "src"):
            if a.get(key) is not None and not (tag == "link" and a.get("rel") in ("preconnect", "dns-prefetch")):
                self.links.append((tag, key, a[key]))


def check_internal_links(outdir: Path) -> tuple[int, int, list[str]]:
    """``(pages, links, problems)``: every relative link of every HTML page of ``outdir``."""
    pages = sorted(p for p in outdir.rglob("*.html") if "_static" not in p.relative_to(outdir).parts)
    parsed = {}
    for page in pages:
        p = _Links()
        p.feed(page.read_text(encoding="utf-8", errors="replace"))
        parsed[page.resolve()] = p
    problems, count = [], 0
    for page, p in parsed.items():
        for tag, key, link in p.links:
            parts = urlsplit(link)
            if parts.scheme or parts.netloc or link.startswith(("mailto:", "javascript:", "data:")):
                if parts.scheme in ("http", "https") and tag in ("script", "link", "img") and key in ("src", "href"):
                    # a resource the page would load from the network: not allowed offline
                    problems.append(f"{page.relative_to(outdir)}: loads {link} from the network")
                continue
            count += 1
            target = page if not parts.path else (page.parent / unquote(parts.path)).resolve()
            if target.is_dir():
                target = target / "index.html"
            if not target.exists():
                problems.append(f"{page.relative_to(outdir)}: {link} -> missing file")
                continue
            if parts.fragment and target.suffix == ".html":
                ids = parsed.get(target)
                if ids is not None and unquote(parts.fragment) not in ids.ids:
                    problems.append(f"{page.relative_to(outdir)}: {link} -> no anchor #{parts.fragment}")
    return len(pages), count, problems


def _on_build_finished(app, exc):
    if exc is not None or app.builder.format != "html":
        return
    from sphinx.util import logging
    logger = logging.getLogger("vsmlab.links")
    pages, count, problems = check_internal_links(Path(app.outdir))
    for problem in problems:
        logger.warning("broken internal link: %s", problem)
    # printed whatever the verbosity (make docs builds with -q): the last lines of the build say what was checked
    print(f"internal links: {count} links in {pages} pages checked, {len(problems)} broken", file=sys.stderr)
    seconds = getattr(app, "vsmlab_run_seconds", 0.0)
    if seconds:
        print(f"vsmlab-run: the user guide's commands ran in {seconds:.1f} s", file=sys.stderr)


def _resolve_reexport(app, env, node, contnode):
    """A reference to a re-exported name (``vsmlab.configure``, ``vsmlab.viz.map_quantity``) links to the entry
    where the name is documented (``vsmlab.analysis.configure``, ``vsmlab.analysis.map_quantity``)."""
    if node.get("refdomain") != "py":
        return None
    mod, _, name = node.get("reftarget", "").rpartition(".")
    owners = api_index()
    if mod == "vsmlab" and name in vsmlab.__all__:
        obj = getattr(vsmlab, name)
        home = next((owners[p, name] for p in API_PACKAGES if (p, name) in owners
                     and getattr(importlib.import_module(p), name) is obj), None)
    else:
        home = owners.get((mod, name))
    if home is None or home == mod:
        return None
    return env.get_domain("py").resolve_xref(env, node["refdoc"], app.builder, "obj", f"{home}.{name}", node,
                                             contnode)


def _check_api_pages(app, env, docnames):
    """Every documented facade has its page, and every API page is in the API index's toctree."""
    from sphinx.util import logging
    logger = logging.getLogger("vsmlab.api")
    for pkg in API_PACKAGES:
        name = pkg.split(".", 1)[1]
        page = "api/cli-api" if name == "cli" else f"api/{name}"
        if page not in env.found_docs:
            logger.warning("%s has no API page: add docs/%s.rst with '.. vsmlab-api:: %s' and list it in "
                           "docs/api/index.rst", pkg, page, pkg)


def setup(app):
    app.connect("env-updated", lambda app, env: _check_api_pages(app, env, None))
    api, run, cli = _directive_classes()
    app.add_directive("vsmlab-api", api)
    app.add_directive("vsmlab-run", run)
    app.add_directive("vsmlab-cli", cli)
    app.connect("missing-reference", _resolve_reexport)
    app.connect("build-finished", _on_build_finished, priority=900)  # after the MathJax copy
    return {"parallel_read_safe": False}
