"""Sphinx configuration of the railviz documentation.

Build the HTML pages offline with one command from the repository root::

    python -m sphinx -W -b html docs docs/_build/html

``-W`` turns every warning into an error, as the test suite does (``tests/test_docs.py``).
The pages are the Markdown files of this folder (MyST), the notebooks of ``notebooks/``
(rendered as stored, without executing them) and an API reference generated from the
docstrings (autodoc with numpydoc). Nothing is fetched from the network: no intersphinx, no
MathJax (math becomes MathML at build time), no widget scripts from a CDN.
"""

from __future__ import annotations

import html
import pkgutil
import sys
from pathlib import Path

import latex2mathml.converter
from docutils import nodes

ROOT = Path(__file__).resolve().parent.parent
# Document the package of this source tree, also when another copy is installed.
sys.path.insert(0, str(ROOT))

import railviz  # noqa: E402
from sphinx.util import logging  # noqa: E402

logger = logging.getLogger(__name__)

project = "railviz"
author = "the railviz authors"
copyright = "the railviz authors, BSD-3-Clause"  # noqa: A001 (Sphinx's name)
release = railviz.__version__
version = ".".join(release.split(".")[:2])

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.viewcode",
    "numpydoc",
    "myst_nb",  # MyST Markdown pages and notebooks (brings myst_parser with it)
]

# The notebooks live in ../notebooks; docs/notebooks is a link to that folder.
exclude_patterns = ["_build", "**/.ipynb_checkpoints", "Thumbs.db", ".DS_Store"]
source_suffix = {".rst": "restructuredtext", ".md": "myst-nb", ".ipynb": "myst-nb"}
root_doc = "index"

# --- Offline build --------------------------------------------------------------------------
# Math in the docstrings (``:math:``, ``.. math::``) is converted to MathML when the pages are
# built (latex2mathml) and shown by the browser itself, instead of by MathJax from a CDN.
html_math_renderer = "mathml"
# myst-nb would load require.js and the widget manager from a CDN for ipywidgets output.
nb_ipywidgets_js = {}

# --- Notebooks ------------------------------------------------------------------------------
# Stored without outputs and executed by tests/test_notebooks.py; the docs show them as stored.
nb_execution_mode = "off"
nb_merge_streams = True

# --- MyST -----------------------------------------------------------------------------------
myst_enable_extensions = ["deflist", "colon_fence"]
myst_heading_anchors = 3

# --- API reference --------------------------------------------------------------------------
autodoc_default_options = {"members": True, "member-order": "bysource"}
autodoc_typehints = "none"  # the numpydoc sections carry types and units
autodoc_preserve_defaults = True
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False
# A cross-reference to something outside railviz (numpy, pandas) has no target offline, and a
# few docstrings name objects of private modules: broken references are not errors (yet).
# `python -m sphinx -n -b html docs DIR` lists them.
nitpicky = False

# The public modules of railviz, grouped by layer onto the reference pages. A module or package
# that is not (yet) in the tree is skipped; a public module not named here goes onto
# reference/other, so that modules can move without breaking the build. A package is
# documented by its ``__all__``, not module by module.
REFERENCE_PAGES = {
    "reference/models": ["vehicle", "track", "rail", "irregularity", "presets", "parameters", "units"],
    "reference/solver": ["assembly", "newmark", "solver", "static_states", "simulation",
                         "result", "frequency_response"],
    "reference/studies": ["studies"],
    "reference/sensitivity": ["sensitivity"],
    "reference/interfaces": ["cli"],
    "reference/other": [],
}
MODULES_MARKER = ".. railviz-modules"


def public_modules() -> list[str]:
    """Names of railviz's public direct submodules and subpackages (no leading underscore)."""
    return sorted(m.name for m in pkgutil.iter_modules(railviz.__path__)
                  if not m.name.startswith("_"))


def modules_of_page(docname: str) -> list[str]:
    """The existing public modules that the reference page ``docname`` documents."""
    present = public_modules()
    if docname == "reference/other":
        named = {name for names in REFERENCE_PAGES.values() for name in names}
        return [name for name in present if name not in named]
    return [name for name in REFERENCE_PAGES.get(docname, []) if name in present]


def _module_block(name: str) -> str:
    title = f"``railviz.{name}``"
    return f"{title}\n{'-' * len(title)}\n\n.. automodule:: railviz.{name}\n   :members:\n"


def _insert_module_docs(app, docname, source):
    """Fill a reference page's marker with the autodoc blocks of its modules."""
    if docname not in REFERENCE_PAGES or MODULES_MARKER not in source[0]:
        return
    names = modules_of_page(docname)
    text = ("\n".join(_module_block(name) for name in names) if names
            else "Every public module is documented on one of the pages before this one.\n")
    source[0] = source[0].replace(MODULES_MARKER, text)


def _mathml(node, display: str) -> str:
    try:
        return latex2mathml.converter.convert(node.astext(), display=display)
    except Exception as exc:  # the converter raises its own errors on unknown commands
        logger.warning("cannot convert math %r to MathML: %s", node.astext(), exc, location=node)
        return f"<code>{html.escape(node.astext())}</code>"


def _visit_math(translator, node):
    translator.body.append(_mathml(node, "inline"))
    raise nodes.SkipNode


def _visit_math_block(translator, node):
    translator.body.append(translator.starttag(node, "div", CLASS="math"))
    translator.body.append(_mathml(node, "block"))
    translator.body.append("</div>\n")
    raise nodes.SkipNode


MORE_PAGES_MARKER = "railviz-more-pages"


def _insert_more_pages(app, docname, source):
    """List the pages of docs/ that the index does not name at the end of the user guide.

    A page added to docs/ is so part of the guide (after the named ones) until the index gives
    it its place in the reading order, instead of failing the build as a page in no toctree.
    """
    if docname != root_doc or MORE_PAGES_MARKER not in source[0]:
        return
    named = {line.strip() for line in source[0].splitlines()}
    pages = sorted(p.stem for p in Path(app.srcdir).glob("*.md")
                   if p.stem not in named and p.stem != root_doc)
    source[0] = source[0].replace(MORE_PAGES_MARKER, "\n".join(pages))


def _module_sections_as_rubrics(app, what, name, obj, options, lines):
    """Show a module docstring's numpydoc sections (``Examples`` under dashes) as rubrics.

    numpydoc leaves module docstrings as they are, so their section titles would become
    sections of the reference page, each an ``Examples`` entry in the navigation.
    """
    if what != "module":
        return
    out, i = [], 0
    while i < len(lines):
        title = lines[i].strip()
        rule = lines[i + 1].strip() if i + 1 < len(lines) else ""
        if title and rule and set(rule) == {"-"} and len(rule) >= len(title):
            out += [f".. rubric:: {title}", ""]
            i += 2
        else:
            out.append(lines[i])
            i += 1
    lines[:] = out


def _resolve_railviz_reference(app, env, node, contnode):
    """Link a docstring's reference to where the reference pages document the object.

    Docstrings name objects where users import them (``railviz.simulate``, ``Track``), while
    the pages document each under its module (``railviz.simulation.simulate``, or a
    package's ``__all__``). A reference that names a railviz object in another way is linked
    to the documented railviz object of that name, if there is exactly one; a module inside a
    package documented as a whole is linked to the package.
    """
    if node.get("refdomain") != "py":
        return None
    target = node["reftarget"].lstrip("~.")
    last = target.split(".")[-1]
    if target.split(".")[0] not in ("railviz", last):
        return None  # numpy, pandas, ...: no target offline
    domain = env.get_domain("py")
    if node.get("reftype") == "mod":
        # a module inside a package the reference documents as a whole: link the package
        parent = target
        while "." in parent and parent not in domain.modules:
            parent = parent.rsplit(".", 1)[0]
        if parent == target or parent not in domain.modules:
            return None
        return domain.resolve_xref(env, node["refdoc"], app.builder, "mod", parent, node,
                                   contnode)
    matches = [name for name in domain.objects
               if name.startswith("railviz.") and name.rsplit(".", 1)[-1] == last]
    if len(matches) != 1:
        return None
    name = matches[0]
    return domain.resolve_xref(env, node["refdoc"], app.builder, domain.objects[name].objtype,
                               name, node, contnode)


def setup(app):
    app.connect("missing-reference", _resolve_railviz_reference)
    app.connect("autodoc-process-docstring", _module_sections_as_rubrics)
    app.connect("source-read", _insert_module_docs)
    app.connect("source-read", _insert_more_pages)
    app.add_html_math_renderer("mathml", (_visit_math, None), (_visit_math_block, None))
    return {"parallel_read_safe": True}


# --- HTML -----------------------------------------------------------------------------------
html_theme = "alabaster"
html_title = f"railviz {release}"
html_theme_options = {
    "description": "Vertical train–track dynamic interaction",
    "fixed_sidebar": True,
    "page_width": "1180px",
    "sidebar_width": "250px",
    "show_powered_by": False,
    "sidebar_collapse": True,
}
html_sidebars = {"**": ["about.html", "navigation.html", "relations.html", "searchbox.html"]}
html_static_path = []
html_show_sourcelink = False
