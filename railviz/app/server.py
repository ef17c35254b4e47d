"""The dashboard page and its server: ``create_app()`` (one session's page) and ``serve()``.

``serve()`` is what ``railviz app`` runs: it starts the worker pool and loads the compiled
kernels in every worker *before* it accepts the first visitor (the default case is computed
then and kept, so the first page shows its plots at once), binds to 127.0.0.1 unless another
address is given, and stops the workers when the server stops.
"""

from __future__ import annotations


import logging
import signal
import sys
import threading
import time
from functools import partial
from pathlib import Path

import holoviews as hv
import panel as pn

import railviz
from railviz.app.pool import RunPool, get_pool, set_pool
from railviz.app.sensitivity import SensitivityView
from railviz.app.state import SIMULATION_PARAMETERS, RunBudget, SimulationControls
from railviz.app.view import SimulationView, prepare_figures

__all__ = ["create_app", "serve", "TITLE", "DOCS"]

log = logging.getLogger("railviz.app")
TITLE = "railviz — vertical train–track dynamics"
#: The docs/ folder of a source checkout (None when railviz is installed without it).
DOCS = next((p for p in [Path(railviz.__file__).resolve().parents[1] / "docs"] if p.is_dir()), None)
DOC_PAGES = {"The dashboard": "dashboard.md", "The model": "model.md", "Conventions (signs, units)": "conventions.md",
             "Irregularities": "irregularity.md", "Studies": "studies.md", "Sensitivity": "sensitivity.md",
             "Python API": "api.md"}

_STUDY_ROOT = None  # set by serve(); else RAILVIZ_STUDY_ROOT or ./studies


_EXTENSIONS_FOR_ALL = False  # set once `railviz app` loaded the extensions for every session


def _extensions():
    # The server serves Bokeh's and Panel's JavaScript itself: the page works offline.
    pn.extension(throttled=True, notifications=False)
    hv.extension("bokeh", logo=False)


def restore_from_url(view: SimulationView, query: dict) -> list[str]:
    """Set the controls from URL query values, the track first.

    The track comes first, so that a link's own fastener and ground values are not replaced by
    the preset's. Each value goes through :meth:`SimulationControls.try_set`: a refused one
    changes nothing.

    Parameters
    ----------
    view : SimulationView
        The session whose controls are set.
    query : dict of str to str
        The page's query parameters (control name -> value as typed in the link, display
        units); names that are not controls are ignored.

    Returns
    -------
    list of str
        The messages of the refused values (empty if all were taken).
    """
    problems = []
    names = [n for n in ("track", *SIMULATION_PARAMETERS) if n in query]
    for name in dict.fromkeys(names):
        text = query[name]
        value = text if isinstance(text, str) else str(text)
        problem = view.controls.try_set(name, value.strip('"'))
        if problem:
            problems.append(problem)
    return problems


def help_panel():
    """The Help tab: the docs pages of railviz, rendered."""
    if DOCS is None:
        return pn.pane.Markdown("The documentation pages (`docs/*.md`) come with the railviz source.")
    choice = pn.widgets.Select(options={k: v for k, v in DOC_PAGES.items() if (DOCS / v).is_file()},
                               value="dashboard.md", width=320, css_classes=["rv-doc-choice"])
    page = pn.pane.Markdown((DOCS / "dashboard.md").read_text(encoding="utf-8"), sizing_mode="stretch_width",
                            css_classes=["rv-docs"])
    choice.param.watch(lambda e: setattr(page, "object", (DOCS / e.new).read_text(encoding="utf-8")), "value")
    return pn.Column(choice, page, sizing_mode="stretch_width")


def create_app(pool: RunPool | None = None, study_root=None):
    """Build one session's page.

    The controls sit in the sidebar; the tabs are the simulation, compare and sweep, track
    receptance, sensitivity and help. In a served session the controls follow the page's
    URL, and the page is sent with the run's plots if the pool has kept it.

    Parameters
    ----------
    pool : RunPool, optional
        The worker pool; default the server's (:func:`railviz.app.pool.get_pool`), started
        here if it is not yet.
    study_root : path, optional
        Folder under which the sensitivity tab may open study folders; default the server's
        (``railviz app --study-root``, else ``RAILVIZ_STUDY_ROOT`` or ``./studies``).

    Returns
    -------
    panel.template.BootstrapTemplate
        The page; its ``view`` and ``sensitivity`` attributes are the session's views.
    """
    if not _EXTENSIONS_FOR_ALL:  # under `panel serve` each session loads them (0.1 s of a page)
        _extensions()
    pool = pool or get_pool()
    if isinstance(pool, RunPool) and not pool.started:
        # Under `panel serve --warm` this runs before the first visitor: the kernels are loaded
        # and the default case is in the cache when the first page is asked for.
        pool.start(wait=True)
    view = SimulationView(pool=pool)
    in_session = pn.state.curdoc is not None and pn.state.curdoc.session_context is not None
    if in_session and pn.state.location is not None:
        problems = restore_from_url(view, dict(pn.state.location.query_params))
        if problems:
            view.controls.notice = "Some values of the link were refused: " + " ".join(problems)
        pn.state.location.sync(view.controls, {name: name for name in SIMULATION_PARAMETERS})
    # The default case (and any case run before) is in the pool's cache: the page is sent with
    # its plots (in figures drawn ahead, if there are). Otherwise the run starts when the page
    # has loaded.
    shown = in_session and view.show_cached()
    sensitivity = SensitivityView(root=study_root or _STUDY_ROOT)
    # Every tab but the first is built when first opened: the first page carries only what it shows.
    later = [("Compare and sweep", view.compare_panel), ("Track receptance", lambda: view.receptance),
             ("Sensitivity", lambda: sensitivity), ("Help", help_panel)]
    holders = [pn.Column(sizing_mode="stretch_width") for _ in later]
    tabs = pn.Tabs(("Simulation", view.results_panel()), *zip((name for name, _ in later), holders),
                   dynamic=True, sizing_mode="stretch_width", css_classes=["rv-tabs"])

    def on_tab(event):
        if event.new > 0 and not holders[event.new - 1].objects:
            holders[event.new - 1].objects = [later[event.new - 1][1]()]
        view.receptance.active = event.new == 2  # the receptance is computed only while its tab is open

    tabs.param.watch(on_tab, "active")
    # Bootstrap: its CSS and JS are bundled with Panel (the Fast design fetches a web font),
    # so the page works offline.
    template = pn.template.BootstrapTemplate(
        title=TITLE, sidebar=[view.controls_panel()], main=[tabs], sidebar_width=360,
        header_background="#1f5f8b",
        # The page's own status line says when it computes; the template's indicator would
        # change its CSS classes at every server callback, and each such change lays out
        # the whole page again in the browser.
        busy_indicator=None,
    )
    if in_session and not shown:
        pn.state.onload(view.request)
    if in_session:
        # Not later, from a timer: run from one (Bokeh's or Panel's), Panel named its CDN's
        # style sheets instead of the server's, which an offline browser cannot load.
        pn.state.onload(view.load_pane_styles)
        pn.state.on_session_destroyed(lambda context: (view.close(), sensitivity.close()))
        # A few seconds after this page has loaded: the browser may still be drawing it, and on
        # a machine with few cores the server's work would slow that down.
        pn.state.onload(partial(_prepare_next_page, pool, 3.0))
    template.view = view  # for tests and notebooks
    template.sensitivity = sensitivity
    return template


def _prepare_next_page(pool, delay: float = 0.0) -> None:
    """Draw the default case's figures for the next visitor in a thread, after ``delay`` [s]."""
    outcome = pool.cached(SimulationControls().settings()) if hasattr(pool, "cached") else None

    def prepare():
        time.sleep(delay)
        prepare_figures(outcome)

    if outcome is not None:
        threading.Thread(target=prepare, daemon=True, name="railviz-figures").start()


def _warm_page() -> None:
    """Build one page off-line, so that the first visitor does not pay for first-time imports
    and set-up (templates, extensions, Bokeh models)."""
    from bokeh.document import Document

    try:
        create_app().server_doc(Document())
    except Exception:  # noqa: BLE001 - only a speed-up
        log.exception("building a first page failed")


def serve(port: int = 5006, address: str = "127.0.0.1", show: bool = False, workers: int = 2,
          study_root=None, allow_websocket_origin=(), budget: RunBudget | None = None) -> int:
    """Serve the dashboard until interrupted (what ``railviz app`` runs).

    Parameters
    ----------
    port : int
        TCP port [-].
    address : str
        Address to listen on; ``127.0.0.1`` (this machine only) unless another is given.
    show : bool
        Open the page in a browser.
    workers : int
        Worker processes that run the simulations [-].
    study_root : path, optional
        Folder under which visitors may open study folders (sensitivity reruns).
    allow_websocket_origin : sequence of str
        Further ``HOST:PORT`` origins allowed to connect (needed with another address).
    budget : RunBudget, optional
        Largest run a visitor may start.
    """
    global _STUDY_ROOT, _EXTENSIONS_FOR_ALL
    _STUDY_ROOT = Path(study_root).expanduser().resolve() if study_root else None
    _extensions()  # once for every session
    _EXTENSIONS_FOR_ALL = True
    start = time.perf_counter()
    print(f"railviz app: starting {workers} worker process{'es' * (workers > 1)} and loading the compiled "
          "kernels…", flush=True)
    pool = RunPool(workers=workers, **({"budget": budget} if budget else {})).start(wait=True)
    set_pool(pool)
    _warm_page()
    _prepare_next_page(pool)
    print(f"railviz app: ready in {time.perf_counter() - start:.1f} s; serving http://{address}:{port}/ "
          "(Ctrl-C stops)", flush=True)
    origins = [f"{address}:{port}", f"localhost:{port}", f"127.0.0.1:{port}", *allow_websocket_origin]

    server = pn.serve(create_app, port=port, address=address, show=show, title="railviz", start=False, liveness=True,
                      websocket_origin=list(dict.fromkeys(origins)), print_url=False,
                      static_dirs={"docs": str(DOCS)} if DOCS else {})
    loop = server.io_loop

    def stop(signum, frame):  # SIGTERM (kill, systemd) stops like Ctrl-C
        loop.asyncio_loop.call_soon_threadsafe(loop.stop)

    previous = signal.signal(signal.SIGTERM, stop)
    try:
        server.start()
        loop.start()
    except KeyboardInterrupt:
        pass
    finally:
        signal.signal(signal.SIGTERM, previous)
        server.stop()
        pool.shutdown()
        print("railviz app: stopped", file=sys.stderr)
    return 0
