"""The dashboard in a real browser: `railviz app` on a free loopback port, driven by Playwright.

Chromium is Debian's (/usr/bin/chromium, installed by .ci/run); Playwright's own browser
download is not used. Screenshots go to tests/artifacts/ (or $RAILVIZ_ARTIFACTS). The page is
read through the CSS classes the app sets (``rv-...``) and Bokeh's public document models.
"""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import socket
import subprocess
import sys
import time
import urllib.parse
from pathlib import Path

import pytest
from browser_probes import CHROMIUM_FLAGS, JS_TIME_MAXIMA, answers_liveness

ROOT = Path(__file__).resolve().parents[1]
ARTIFACTS = Path(os.environ.get("RAILVIZ_ARTIFACTS", ROOT / "tests" / "artifacts"))
CHROMIUM = os.environ.get("RAILVIZ_CHROMIUM") or shutil.which("chromium") or "/usr/bin/chromium"
TIMEOUT_MS = 90_000  # generous: CI machines are shared

pytestmark = [
    pytest.mark.browser,
    pytest.mark.skipif(not Path(CHROMIUM).exists(), reason=f"Chromium not found at {CHROMIUM}"),
]

JS_TITLES = """() => [...window.Bokeh.documents[0].all_models].filter(m => m.type === 'Title')
    .map(m => m.text || '')"""


@pytest.fixture(scope="session")
def browser_type_launch_args(browser_type_launch_args):
    """pytest-playwright: use Debian's Chromium with flags that work headless in a container."""
    return {**browser_type_launch_args, "executable_path": CHROMIUM, "args": CHROMIUM_FLAGS}


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _sensitivity_table(folder: Path) -> Path | None:
    """None if railviz ships its precomputed sensitivity tables, else a small synthetic one."""
    from railviz import sensitivity
    from railviz.testing import synthetic_study_table

    try:
        sensitivity.load_precomputed()
        return None
    except FileNotFoundError:
        pass
    import warnings

    from railviz._validation import RailvizWarning

    table = synthetic_study_table(
        lambda x: 1 + 2 * x["speed_m_s"] + 0.5 * x["rail_pad_stiffness_N_m"], noise=0.01, seed=1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RailvizWarning)
        ann = sensitivity.ann_sensitivity(table, n_networks=8, iterations=(1000, 2000), seed=0, calibrate=False)
    factorial = sensitivity.factorial_sobol(table, n_bootstrap=20)
    return sensitivity.write_precomputed(folder / "sensitivity_synthetic.csv", ann=ann, factorial=factorial)


def _listening_addresses(port: int) -> set[str]:
    """Local IPv4 addresses listening on ``port`` (from /proc/net/tcp)."""
    found = set()
    for line in Path("/proc/net/tcp").read_text().splitlines()[1:]:
        local, state = line.split()[1], line.split()[3]
        address, p = local.split(":")
        if int(p, 16) == port and state == "0A":  # LISTEN
            found.add(socket.inet_ntoa(bytes.fromhex(address)[::-1]))
    return found


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    """`railviz app` on a free port (its defaults: 127.0.0.1), stopped afterwards."""
    port = _free_port()
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT), env.get("PYTHONPATH", "")]))
    table = _sensitivity_table(tmp_path_factory.mktemp("sensitivity"))
    if table is not None:  # the package's tables are not there: chart a synthetic study
        env["RAILVIZ_SENSITIVITY_TABLE"] = str(table)
    log = ARTIFACTS / "railviz-app.log"
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    with open(log, "wb") as out:
        proc = subprocess.Popen([sys.executable, "-m", "railviz.cli", "app", "--port", str(port)],
                                cwd=ROOT, env=env, stdout=out, stderr=subprocess.STDOUT)
    try:
        deadline = time.monotonic() + 240
        while True:
            if proc.poll() is not None:
                pytest.fail(f"railviz app exited with {proc.returncode}:\n{log.read_text(errors='replace')}")
            if answers_liveness(port):
                break
            if time.monotonic() > deadline:
                pytest.fail("railviz app did not answer within 240 s")
            time.sleep(0.3)
        yield {"url": f"http://127.0.0.1:{port}/", "port": port, "proc": proc}
    finally:
        proc.terminate()  # SIGTERM: the server stops its workers and exits
        try:
            proc.wait(30)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


@pytest.fixture
def console(page):
    """Console errors, uncaught exceptions and requests to any host but this machine (the page
    must work offline: a style sheet or script named on a CDN fails to load there)."""
    errors = []
    page.on("console", lambda msg: errors.append(f"console.{msg.type}: {msg.text}") if msg.type == "error" else None)
    page.on("pageerror", lambda exc: errors.append(f"pageerror: {exc}"))
    page.on("request", lambda request: None if _on_this_machine(request.url)
            else errors.append(f"request off this machine: {request.url}"))
    return errors


def _on_this_machine(url: str) -> bool:
    parts = urllib.parse.urlsplit(url)
    return parts.scheme in ("data", "blob", "about") or parts.hostname in ("127.0.0.1", "localhost")


def _open(page, url):
    page.set_viewport_size({"width": 1500, "height": 1100})
    page.goto(url, timeout=TIMEOUT_MS)
    page.locator(".rv-summary .rv-value").first.wait_for(timeout=TIMEOUT_MS)
    _wait_idle(page)
    return page


@pytest.fixture
def app(page, console, server):
    """The page with the default case shown."""
    return _open(page, server["url"])


def _wait_idle(page):
    page.locator(".rv-status-text[data-busy='0']").wait_for(timeout=TIMEOUT_MS)


def _summary(page) -> str:
    return page.locator(".rv-summary").first.inner_text()


def _number(page, name: str) -> float:
    match = re.search(rf"{re.escape(name)}:\s*([-+0-9.e]+)", _summary(page))
    assert match, f"{name!r} not in the summary:\n{_summary(page)}"
    return float(match.group(1))


def _wait_summary(page, text: str):
    page.locator(f".rv-summary:has-text('{text}')").wait_for(timeout=TIMEOUT_MS)
    _wait_idle(page)


def _type_into(page, css_class: str, value: str):
    """Type a value into the number box of a field and commit it with Enter."""
    box = page.locator(f".{css_class} input").first
    box.click()
    box.fill(value)
    box.press("Enter")


def _screenshot(page, name: str) -> Path:
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    path = ARTIFACTS / name
    page.screenshot(path=str(path), full_page=True)
    return path


# --- tests --------------------------------------------------------------------------------------
def test_served_on_this_machine_only_with_the_default_plots(app, console, server):
    page = app
    assert _listening_addresses(server["port"]) == {"127.0.0.1"}
    assert "ALn688 on alcamo-marsala at 90 km/h" in _summary(page)
    assert _number(page, "Degrees of freedom") == 410
    titles = page.evaluate(JS_TITLES)
    for title in ("Rail acceleration at mid-track", "Sleeper acceleration", "Wheel–rail contact forces",
                  "Rail–sleeper force", "Rail displacement at mid-track", "Irregularity profile",
                  "Spectra of the accelerations"):
        assert any(t.startswith(title) for t in titles), title
    maxima = page.evaluate(JS_TIME_MAXIMA)
    assert maxima and max(maxima) > 1.0  # about 1.8 s of travel at 90 km/h
    assert page.locator(".rv-error").first.is_hidden()
    for width in (1024, 1920):  # readable on a laptop and a projector: screenshots to look at
        page.set_viewport_size({"width": width, "height": 1000})
        page.wait_for_timeout(500)
        plot = page.locator(".rv-plot").first.bounding_box()
        assert plot["x"] + plot["width"] <= width  # nothing cut off on the right
        _screenshot(page, f"dashboard-{width}px.png")
    assert not console, console


def test_a_slider_step_redraws_and_a_bad_typed_value_is_refused_next_to_its_field(app, console):
    page = app
    before = set(page.evaluate(JS_TIME_MAXIMA))
    handle = page.locator(".rv-speed .noUi-handle").first
    handle.focus()
    handle.press("ArrowRight")  # one step: 90 -> 95 km/h
    _wait_summary(page, "at 95 km/h")
    page.wait_for_function(f"(before) => ({JS_TIME_MAXIMA})().some(v => !before.includes(v))",
                           arg=list(before), timeout=TIMEOUT_MS)
    after = set(page.evaluate(JS_TIME_MAXIMA))
    assert min(after) < min(before)  # the same section is crossed faster
    assert "speed_kmh=95" in page.url  # the link carries the settings
    _type_into(page, "rv-speed", "-5")
    message = page.locator(".rv-field-error-speed_kmh .rv-field-message").first
    message.wait_for(state="visible", timeout=TIMEOUT_MS)
    assert "allowed from 1 to 720 km/h" in message.inner_text()
    page.wait_for_timeout(500)
    assert "at 95 km/h" in _summary(page) and page.locator(".rv-speed input").first.input_value() == "95"
    assert not console, console


def test_a_shared_link_restores_the_settings(page, console, server):
    _open(page, server["url"] + "?vehicle=C62A&track=uic60-rigid-sand&speed_kmh=72&rail_pad_stiffness_MN_m=500")
    _wait_summary(page, "C62A on uic60-rigid-sand at 72 km/h")
    assert "fastener stiffness 500" in _summary(page)
    with page.expect_download(timeout=TIMEOUT_MS) as info:
        page.locator(".rv-toml a, .rv-toml button").first.click()
    text = Path(info.value.path()).read_text()
    assert 'vehicle = "C62A"' in text and "rail_pad_stiffness = 500000000.0" in text
    assert not console, console


def test_roughness_and_corrugation_round_trip_through_the_link(page, console, server):
    query = ("?roughness=iso3095&roughness_level_dB=6&corrugation=periodic&corrugation_wavelength_mm=27"
             "&corrugation_depth_um=20&dt_us=50&filter_Hz=2000")
    _open(page, server["url"] + query)
    _wait_summary(page, "roughness ISO 3095 +6 dB + periodic corrugation 27 mm, 20 µm")
    # the roughness reaches 2.8 kHz at 90 km/h: 50 µs gives 7 steps per period, and the page says so
    note = page.locator(".rv-resolution .rv-resolution-text").first
    note.wait_for(state="visible", timeout=TIMEOUT_MS)
    assert "time step of 50 µs" in note.inner_text() and "at most" in note.inner_text()
    # a changed level goes into the link, and a refused one says the range in dB
    _type_into(page, "rv-field-roughness_level_dB", "10")
    _wait_summary(page, "roughness ISO 3095 +10 dB")
    assert "roughness_level_dB=10" in page.url and "corrugation_wavelength_mm=27" in page.url
    _type_into(page, "rv-field-roughness_level_dB", "99")
    message = page.locator(".rv-field-error-roughness_level_dB .rv-field-message").first
    message.wait_for(state="visible", timeout=TIMEOUT_MS)
    assert "99 dB refused; allowed from -40 to 40 dB" in message.inner_text()
    assert page.locator(".rv-field-roughness_level_dB input").first.input_value() == "10"
    # opening the link restores the same case
    other = page.context.new_page()
    try:
        _open(other, page.url)
        _wait_summary(other, "roughness ISO 3095 +10 dB + periodic corrugation 27 mm, 20 µm")
    finally:
        other.close()
    assert not console, console


def test_presentation_mode_enlarges_the_sidebar(app, console):
    page = app
    label = page.locator(".rv-speed .bk-slider-title").first.element_handle()
    box = page.locator(".rv-speed input").first.element_handle()
    menu = page.locator(".rv-field-track select").first.element_handle()
    size = lambda el: page.evaluate("(el) => parseFloat(getComputedStyle(el).fontSize)", el)  # noqa: E731
    before = [size(el) for el in (label, box, menu)]
    page.locator(".rv-presentation input").first.check()
    page.wait_for_function("(args) => parseFloat(getComputedStyle(args[0]).fontSize) > args[1]",
                           arg=[box, before[1]], timeout=TIMEOUT_MS)
    after = [size(el) for el in (label, box, menu)]
    assert all(a >= 1.15 * b for a, b in zip(after, before)), (before, after)
    _wait_idle(page)
    _screenshot(page, "dashboard-presentation.png")
    assert not console, console


def _pads_resonance(page) -> int | None:
    match = re.search(r"rail on the pads (\d+) Hz", page.locator(".rv-receptance-text").first.inner_text())
    return int(match.group(1)) if match else None


def test_the_receptance_tab_follows_a_track_slider(app, console):
    page = app
    page.locator(".bk-tab", has_text="Track receptance").first.click()
    page.locator(".rv-receptance-text", has_text="rail on the pads").first.wait_for(timeout=TIMEOUT_MS)
    page.locator(".rv-receptance-magnitude canvas").first.wait_for(timeout=TIMEOUT_MS)
    before = _pads_resonance(page)
    handle = page.locator(".rv-field-rail_pad_stiffness_MN_m .noUi-handle").first
    handle.focus()
    handle.press("ArrowRight")  # stiffer pads: the rail-on-pads resonance rises
    deadline = time.monotonic() + TIMEOUT_MS / 1000
    while (_pads_resonance(page) or before) <= before and time.monotonic() < deadline:
        page.wait_for_timeout(100)
    assert _pads_resonance(page) > before
    assert not console, console


def test_a_light_session_is_answered_while_a_heavy_one_runs(browser, server):
    heavy = browser.new_page(viewport={"width": 1200, "height": 900})
    light = browser.new_page(viewport={"width": 1200, "height": 900})
    try:
        # six cars at 40 km/h with a 50 µs step on the 289 m section fitted to them (273,000
        # steps, inside the run budget): tens of seconds on one worker
        heavy.goto(server["url"] + "?n_vehicles=6&speed_kmh=40&dt_us=50", timeout=TIMEOUT_MS)
        heavy.locator(".rv-status-text[data-busy='1']").wait_for(timeout=TIMEOUT_MS)
        _open(light, server["url"])
        handle = light.locator(".rv-speed .noUi-handle").first
        handle.focus()
        handle.press("ArrowLeft")  # 85 km/h: a new run, on the other worker
        _wait_summary(light, "at 85 km/h")
        assert heavy.locator(".rv-status-text[data-busy='1']").count() == 1  # still computing
        assert "6 × ALn688" not in _summary(heavy)
    finally:
        heavy.close()  # the session ends: its run is stopped
        light.close()


def test_sensitivity_tab_shows_its_charts(app, console):
    page = app
    page.locator(".bk-tab", has_text="Sensitivity").first.click()
    page.locator(".rv-sens-chart canvas").first.wait_for(timeout=TIMEOUT_MS)
    assert page.locator(".rv-sens-chart").count() >= 3
    titles = page.evaluate(JS_TITLES)
    assert any("Garson" in t for t in titles), titles
    _screenshot(page, "dashboard-sensitivity.png")
    assert not console, console


def test_the_server_stops_cleanly_on_sigterm(server):
    """Last in the module: SIGTERM stops the server and its worker processes."""
    proc = server["proc"]
    children = _children(proc.pid)
    assert children  # the fork server and the workers
    proc.terminate()
    assert proc.wait(30) == 0
    deadline = time.monotonic() + 15
    while any(_alive(pid) for pid in children) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not [pid for pid in children if _alive(pid)]


def _children(pid: int) -> list[int]:
    found, todo = [], [pid]
    while todo:
        parent = todo.pop()
        with contextlib.suppress(OSError):
            for task in Path(f"/proc/{parent}/task").iterdir():
                kids = (task / "children").read_text().split()
                found += [int(k) for k in kids]
                todo += [int(k) for k in kids]
    return found


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().split()[2]
    except OSError:
        return False
    return state != "Z"
