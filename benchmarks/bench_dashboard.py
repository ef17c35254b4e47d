"""End-to-end times of the dashboard, measured by driving it in headless Chromium.

Starts ``railviz app`` on a free loopback port (or uses ``--url``; the server start, which
loads the compiled kernels in the workers, is timed separately), then times in the browser:

- the first page: from opening the URL until the default case's key numbers and plots show
  (timed in the page, from the start of its navigation, until Bokeh has drawn every figure);
- a slider change: one step of the speed slider (keyboard), from the key press until the page
  shows the key numbers of the new speed, the plotted data has changed and the busy indicator
  is off, timed in the page itself (target: 0.5 s on a quiet machine); the part of it that is
  not the solver's run is printed too, and the default case (one vehicle; the rounds alternate
  one and two) apart from the first change after the page opened;
- a train change: one step of the "vehicles in the train" slider, 1 -> 2 or 2 -> 1 vehicles,
  until the page shows the new train and is idle (target: 1.5 s);
- the track receptance tab: from the click on the tab until its figures and resonances show,
  then one step of the fastener stiffness slider until the named rail-on-pads resonance
  changes (target: about 1 s).

Every change is to settings not computed before, so no result comes from the server's cache.

Usage::

    python benchmarks/bench_dashboard.py                 # 6 rounds, prints a table
    python benchmarks/bench_dashboard.py --rounds 10 --json bench.json
    python benchmarks/bench_dashboard.py --url http://127.0.0.1:5006/
    python benchmarks/bench_dashboard.py --settle 5     # wait 5 s before the first change

With ``NUMBA_CACHE_DIR`` set to an empty folder the server start includes compiling the kernels
(the first page must not wait for that: the server accepts visitors only once its workers are
ready).

Needs playwright and Chromium (``/usr/bin/chromium`` or ``--chromium PATH``).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import re
import socket
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
# Chromium's flags and the page probes are the browser tests' own, kept in one place.
sys.path.insert(0, str(ROOT / "tests"))
from browser_probes import CHROMIUM_FLAGS, JS_TIME_MAXIMA, answers_liveness  # noqa: E402

TARGETS_S = {"first page": 3.0, "another page": 3.0, "slider change": 0.5, "train change": 1.5,
             "receptance tab": 1.0, "receptance update": 1.0}



def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@contextlib.contextmanager
def serve(port: int, timeout: float = 900.0):
    """Run `railviz app` on 127.0.0.1:port until the block ends; yields (url, start-up time)."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT), env.get("PYTHONPATH", "")]))
    start = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-m", "railviz.cli", "app", "--port", str(port)], cwd=ROOT, env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + timeout
        while True:
            if proc.poll() is not None:
                raise RuntimeError(f"railviz app exited: {proc.stderr.read().decode(errors='replace')}")
            if answers_liveness(port):
                break
            if time.monotonic() > deadline:
                raise RuntimeError("railviz app did not answer /liveness in time")
            time.sleep(0.2)
        yield f"http://127.0.0.1:{port}/", time.perf_counter() - start
    finally:
        proc.terminate()
        try:
            proc.wait(30)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def _summary(page) -> str:
    return page.locator(".rv-summary").first.inner_text()


# In the page: from the key press (a listener on the document) to the animation frame after the
# one at which the key numbers name the new run, the plotted data has changed (if asked) and the
# status says idle, read from the page's Bokeh models at every frame: by then the figures have
# been drawn with the new data. This is the time the visitor waits. (Playwright's own waits poll at growing intervals, up to 0.5 s,
# and add their round trips: they serve only to wait here, not to time.)
JS_ARM = """([expect, before, data]) => {
  const re = new RegExp(expect);
  window.__rv = {press: null, done: null};
  document.addEventListener('keydown', () => { if (window.__rv.press === null) window.__rv.press = performance.now(); },
                            {capture: true, once: true});
  const models = () => window.Bokeh.documents.flatMap(d => [...d.all_models]);
  const text = (cls) => models().filter(m => (m.css_classes || []).includes(cls)).map(m => m.text || '').join(' ');
  const decode = (t) => { const e = document.createElement('textarea'); e.innerHTML = t; return e.value; };
  const times = %s;
  const frame = () => {
    if (window.__rv.press !== null) {
      const label = decode(text('rv-summary-pane')).match(/rv-label[^>]*>([^<]*)</);
      const ok = label && re.test(label[1]) && decode(text('rv-status')).includes("data-busy='0'")
                 && (!data || times().some(v => !before.includes(v)));
      // one frame more: the frame in which the new data arrived, and Bokeh drew it, is done
      if (ok) { requestAnimationFrame(() => { window.__rv.done = performance.now(); }); return; }
    }
    requestAnimationFrame(frame);
  };
  requestAnimationFrame(frame);
}""" % JS_TIME_MAXIMA


def _step(page, css_class: str, key: str, expect: str, data_changes: bool) -> float:
    """Press ``key`` on a slider handle; seconds, measured in the page, until the run's label
    matches the regular expression ``expect``, the plotted data changed and the page is idle."""
    before = list(page.evaluate(JS_TIME_MAXIMA))
    handle = page.locator(f".{css_class} .noUi-handle").first
    handle.focus()
    page.evaluate(JS_ARM, [expect, before, data_changes])
    handle.press(key)
    page.wait_for_function("() => window.__rv.done !== null", timeout=120_000)
    press, done = page.evaluate("() => [window.__rv.press, window.__rv.done]")
    page.locator(".rv-label", has_text=re.compile(expect)).first.wait_for(timeout=120_000)  # and it shows
    return (done - press) / 1000.0


# In the page, from the start of its navigation: the animation frame after the first one in
# which the key numbers and the plotted data are in the page's models and every root view of
# Bokeh has finished rendering (its figures drawn). What the page does after that (it loads its
# panes' style sheets once, a whole-page layout) is not part of its first view.
JS_FIRST_VIEW = """(() => {
  window.__rv_first = null;
  const maxima = %s;
  const shown = () => {
    const B = window.Bokeh;
    if (!B || !B.documents || !B.documents.length || !B.index || !B.index.roots) return false;
    const roots = [...B.index.roots];
    if (!roots.length || !roots.every(v => v.has_finished())) return false;
    const models = B.documents.flatMap(d => [...d.all_models]);
    return models.some(m => (m.css_classes || []).includes('rv-summary-pane') && (m.text || '').includes('rv-value'))
           && maxima().length >= 5;
  };
  const frame = () => {
    if (shown()) { requestAnimationFrame(() => { window.__rv_first = performance.now(); }); return; }
    requestAnimationFrame(frame);
  };
  requestAnimationFrame(frame);
})()""" % JS_TIME_MAXIMA


def _open_page(browser, url: str):
    """A new page on ``url`` and the seconds, timed in the page from the start of its
    navigation, until its key numbers and plots show."""
    page = browser.new_page(viewport={"width": 1500, "height": 1100})
    page.add_init_script(script=JS_FIRST_VIEW)
    page.goto(url, timeout=120_000)
    page.locator(".rv-summary .rv-value").first.wait_for(timeout=120_000)
    page.wait_for_function("() => window.__rv_first !== null", timeout=120_000)
    return page, page.evaluate("() => window.__rv_first") / 1000.0


def measure(url: str, rounds: int, chromium: str, screenshot: str | None = None, settle: float = 0.3) -> dict:
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=chromium, args=CHROMIUM_FLAGS)
        page, first = _open_page(browser, url)
        second_page, second = _open_page(browser, url)
        second_page.close()
        sliders, trains, status = [], [], []
        speed, cars = 90, 1
        for k in range(rounds):
            # let the page settle, as a user would (before the first change: ``settle`` [s])
            page.wait_for_timeout(1000 * settle if k == 0 else 300)
            speed += 5  # the slider's step
            sliders.append(_step(page, "rv-speed", "ArrowRight", f" at {speed} km/h", True))
            status.append(page.locator(".rv-status-text").first.inner_text())
            page.wait_for_timeout(300)
            key, cars = ("ArrowRight", 2) if cars == 1 else ("ArrowLeft", 1)
            label = f"^2 × ALn688 on alcamo-marsala at {speed} km/h" if cars == 2 else \
                f"^ALn688 on alcamo-marsala at {speed} km/h"
            trains.append(_step(page, "rv-n-vehicles", key, label, False))
        if screenshot:
            page.screenshot(path=screenshot, full_page=True)
        tab, updates = _receptance(page, rounds)
        browser.close()
    return {"first page": [first], "another page": [second], "slider change": sliders, "train change": trains,
            "receptance tab": [tab], "receptance update": updates, "server status": status}


def _pads_resonance(page) -> str:
    match = re.search(r"rail on the pads (\d+) Hz", page.locator(".rv-receptance-text").first.inner_text())
    return match.group(1) if match else ""


def _receptance(page, rounds: int) -> tuple[float, list[float]]:
    """Seconds until the receptance tab shows, and per fastener slider step until it follows."""
    start = time.perf_counter()
    page.locator(".bk-tab", has_text="Track receptance").first.click()
    page.locator(".rv-receptance-text", has_text="rail on the pads").first.wait_for(timeout=120_000)
    page.locator(".rv-receptance-magnitude canvas").first.wait_for(timeout=120_000)
    tab = time.perf_counter() - start
    updates = []
    for _ in range(rounds):
        page.wait_for_timeout(300)
        before = _pads_resonance(page)
        handle = page.locator(".rv-field-rail_pad_stiffness_MN_m .noUi-handle").first
        handle.focus()
        start = time.perf_counter()
        handle.press("ArrowRight")
        while _pads_resonance(page) in ("", before) and time.perf_counter() - start < 120:
            page.wait_for_timeout(20)
        updates.append(time.perf_counter() - start)
    return tab, updates


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--url", help="an already running app (default: start one on a free port)")
    parser.add_argument("--rounds", type=int, default=6, help="slider and train changes to time (each)")
    parser.add_argument("--chromium", default="/usr/bin/chromium")
    parser.add_argument("--json", help="also write the numbers to this file")
    parser.add_argument("--screenshot", help="save a screenshot of the page at the end")
    parser.add_argument("--settle", type=float, default=0.3,
                        help="seconds between the pages' opening and the first change")
    args = parser.parse_args(argv)
    startup = None
    if args.url:
        stats = measure(args.url, args.rounds, args.chromium, args.screenshot, args.settle)
    else:
        with serve(free_port()) as (url, startup):
            stats = measure(url, args.rounds, args.chromium, args.screenshot, args.settle)
    load = os.getloadavg()
    print(f"machine: {os.cpu_count()} cores, load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} "
          "(other processes slow everything down)")
    if startup is not None:
        print(f"server start (workers, compiled kernels, default case): {startup:.1f} s")
    for name, target in TARGETS_S.items():
        times = stats[name]
        print(f"{name:14s} median {statistics.median(times):.2f} s, min {min(times):.2f} s, max {max(times):.2f} s "
              f"over {len(times)} (target {target} s on a quiet machine)")
    solver = [float(m.group(1)) for m in (re.search(r"solver ([0-9.]+) s", t) for t in stats["server status"]) if m]
    if len(solver) == len(stats["slider change"]):
        rest = [total - run for total, run in zip(stats["slider change"], solver)]
        stats["slider change, solver"], stats["slider change, rest"] = solver, rest
        print(f"slider change  of which the solver median {statistics.median(solver):.2f} s; everything else "
              f"(browser, server, workers' hand-over) median {statistics.median(rest):.2f} s, "
              f"min {min(rest):.2f} s, max {max(rest):.2f} s")
    # the rounds alternate the train: even rounds change the speed of the default case (one
    # vehicle), odd rounds of two vehicles; round 0 is also the first change after the page opened
    one, two = stats["slider change"][0::2], stats["slider change"][1::2]
    if len(one) > 1 and two:
        print(f"slider change  the default case (1 vehicle): median {statistics.median(one[1:]):.2f} s "
              f"over {len(one) - 1}, the first change after the page opened {one[0]:.2f} s; "
              f"2 vehicles: median {statistics.median(two):.2f} s over {len(two)}")
    print("server side of the slider changes:", "; ".join(sorted(set(stats["server status"]))[:3]))
    stats["load_average"] = load
    stats["startup_s"] = startup
    if args.json:
        Path(args.json).write_text(json.dumps(stats, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
