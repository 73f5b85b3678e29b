"""The δ slider of lesson 04, and the set-up menu of lesson 10, in a real JupyterLab, in
headless Chromium.

The server is started by ``make lab`` itself (with a free port, a random token and a
throw-away settings folder that also turns autosave off, so the lesson on disk is never
rewritten); the notebook is run top to bottom, the "delta" slider is given a new value,
and the figure and the printed noise line must both change, quickly and without an error
in the page or in a widget. The server (and so its kernel) is stopped afterwards, pass or
fail. Deselect with ``-m "not browser"``.
"""
import json
import os
import re
import shutil
import signal
import socket
import subprocess
import time
import urllib.error
import urllib.request
from pathlib import Path

import pytest

pytestmark = pytest.mark.browser

REPO = Path(__file__).resolve().parents[1]
NOTEBOOK = "04_delta_term.ipynb"
WALLS = "10_walls_and_pairs.ipynb"     # its menu redraws a SPHERIC Test 2 run
# the new run is the options' run: completed, and its wall contact acted (paper's scheme: 0)
WALLS_LINE = re.compile(r"three options, completed at t = \S+ s: closest pair \S+ dx, .*"
                        r"mirror corrections 0, wall contacts [1-9]\d*")
WALLS_REDRAW_LIMIT_S = 30.0            # a 1 s SPHERIC Test 2 run at H/dx 16: 3 s here
CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update",
                 "--disable-sync"]
NOISE_LINE = re.compile(r"noise index \S+ rho g H, \S+ PPE iterations per step, "
                        r"hydrostatic error \S+ rho g H")
REDRAW_LIMIT_S = 5.0           # a 2 s hydrostatic run plus the PNG's round trip
RUN_ALL_TIMEOUT_S = 600        # the whole lesson, numba's cache possibly cold
# Console errors to ignore, each as (pattern, reason): none so far, every error fails the test
# (a clean run logs only two console.debug lines: the workspace and the kernel's WebSocket).
IGNORED_CONSOLE = []
# true once the output area shows an image other than ``old``, or a traceback in its place
NEW_FIGURE = """([out, old]) => { const i = out.querySelector('img');
                                 return (i && i.src && i.getAttribute('src') !== old)
                                        || out.textContent.includes('Traceback'); }"""


def _install_hint():
    return ('needs Debian\'s chromium and playwright from PyPI: apt-get install -y chromium; '
            'pip install -e ".[test]" (never "playwright install": the browser is the '
            'system one)')


@pytest.fixture(scope="module")
def sync_playwright():
    if shutil.which("chromium") is None or not os.path.exists(CHROMIUM):
        pytest.skip("chromium not found: " + _install_hint())
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        pytest.skip("playwright not importable: " + _install_hint())
    return sync_playwright


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _api(base, token, path, method="GET"):
    req = urllib.request.Request(f"{base}{path}", method=method,
                                 headers={"Authorization": f"token {token}"})
    with urllib.request.urlopen(req, timeout=10) as r:
        body = r.read()
    return json.loads(body) if body else None


def _descendants(pid):
    """Every process below ``pid`` (the kernel runs in a session of its own, so killing
    the server's process group does not reach it)."""
    out, todo = [], [pid]
    while todo:
        p = todo.pop()
        try:
            kids = Path(f"/proc/{p}/task/{p}/children").read_text().split()
        except OSError:
            kids = []
        out += [int(k) for k in kids]
        todo += [int(k) for k in kids]
    return out


def _stop(proc, base, token):
    try:                                 # the kernels first, politely, through the server
        for k in _api(base, token, "/api/kernels"):
            _api(base, token, f"/api/kernels/{k['id']}", method="DELETE")
    except (OSError, ValueError):
        pass
    left = _descendants(proc.pid)
    try:
        os.killpg(proc.pid, signal.SIGTERM)
    except ProcessLookupError:
        pass
    try:
        proc.wait(timeout=20)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
    for pid in left:                     # anything that outlived its server, by its pid
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass


@pytest.fixture(scope="module")
def lab(tmp_path_factory, sync_playwright):
    """``make lab`` on a free port with a random token; yields (base URL, token, state
    folder). Stops the server and its kernel afterwards, whatever happened."""
    import secrets
    for name in (NOTEBOOK, WALLS):
        if not (REPO / "notebooks" / name).exists():
            pytest.fail(f"notebooks/{name} is missing")
    state = tmp_path_factory.mktemp("lab-state")
    docmanager = state / "settings" / "@jupyterlab" / "docmanager-extension"
    docmanager.mkdir(parents=True)
    (docmanager / "plugin.jupyterlab-settings").write_text('{"autosave": false}\n')
    log = state / "lab.log"
    # opening a lesson makes JupyterLab write a checkpoint copy (git ignores it): ours go
    checkpoints = [REPO / "notebooks" / ".ipynb_checkpoints"
                   / n.replace(".ipynb", "-checkpoint.ipynb") for n in (NOTEBOOK, WALLS)]
    had = [c.exists() for c in checkpoints]
    for attempt in range(3):             # a free port may be taken before the server binds
        port, token = _free_port(), secrets.token_hex(16)
        base = f"http://127.0.0.1:{port}"
        with open(log, "w") as fh:
            proc = subprocess.Popen(
                ["make", "--no-print-directory", "lab", f"LAB_PORT={port}",
                 f"LAB_TOKEN={token}", f"LAB_STATE={state}"],
                cwd=REPO, stdout=fh, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                start_new_session=True)
        try:
            deadline = time.monotonic() + 300   # make may first (re)build the venv
            while time.monotonic() < deadline and proc.poll() is None:
                try:
                    _api(base, token, "/api/status")
                    break
                except (OSError, ValueError):
                    time.sleep(0.5)
            if proc.poll() is not None:
                if attempt < 2 and "already in use" in log.read_text():
                    continue
                pytest.fail(f"make lab exited with {proc.returncode}:\n{log.read_text()[-3000:]}")
            if time.monotonic() >= deadline:
                pytest.fail(f"make lab did not answer in 300 s:\n{log.read_text()[-3000:]}")
            yield base, token, state
            return
        finally:
            _stop(proc, base, token)
            for checkpoint, existed in zip(checkpoints, had):
                if not existed and checkpoint.exists():
                    checkpoint.unlink()
            folder = checkpoints[0].parent
            if folder.exists() and not any(folder.iterdir()):
                folder.rmdir()


def _notebook_state(page):
    return page.evaluate("""() => {
        const w = window.jupyterapp.shell.currentWidget;
        if (!w || !w.content || !w.sessionContext) return null;
        const cells = w.content.widgets.filter(c => c.model.type === 'code');
        const errors = [];
        for (const c of cells)
            for (const o of c.model.outputs.toJSON())
                if (o.output_type === 'error') errors.push(o.ename + ': ' + o.evalue);
        const kernel = w.sessionContext.session && w.sessionContext.session.kernel;
        return {path: w.context.path, cells: cells.length,
                counted: cells.filter(c => c.model.executionCount !== null).length,
                status: kernel ? kernel.status : 'none', errors};
    }""")


def _wait(page, predicate, timeout, what):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        st = _notebook_state(page)
        if st is not None and predicate(st):
            return st
        page.wait_for_timeout(250)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}: {_notebook_state(page)}")


def test_delta_slider_redraws_the_figure_and_the_noise_line(lab, sync_playwright, capsys):
    from playwright.sync_api import TimeoutError as PlaywrightTimeout
    base, token, state = lab
    t_start = time.perf_counter()
    console, page_errors = [], []
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, headless=True, args=CHROMIUM_ARGS)
        page = browser.new_page(viewport={"width": 1400, "height": 1000})
        try:
            page.on("console", lambda m: console.append((m.type, m.text)))
            page.on("pageerror", lambda e: page_errors.append(str(e)))
            _run_all(page, base, token, NOTEBOOK)
            t_run = time.perf_counter() - t_start

            delta_label = page.locator(".widget-label", has_text=re.compile(r"^\s*delta\s*$"))
            box = page.locator(".widget-vbox").filter(has=delta_label).filter(
                has=page.locator(".widget-output", has_text=NOISE_LINE)).last
            slider = box.locator(".widget-slider").filter(has=delta_label).first
            readout = slider.locator(".widget-readout")
            output = box.locator(".widget-output").first
            image = output.locator("img").first
            try:
                box.scroll_into_view_if_needed(timeout=30_000)
                image.wait_for(state="visible", timeout=30_000)
            except PlaywrightTimeout:
                raise AssertionError("no delta slider above a figure (is ISPH_TEACH_STATIC set, or "
                                     "MPLBACKEND=Agg reaching the kernel?)") from None
            src_before, text_before = image.get_attribute("src"), output.text_content()
            assert NOISE_LINE.search(text_before), f"no noise line before: {text_before!r}"
            value_before = readout.text_content().strip()
            new_value = "0.10" if value_before not in ("0.10", "0.1") else "0.20"

            readout.scroll_into_view_if_needed()
            readout.fill(new_value)
            t0 = time.perf_counter()
            readout.press("Enter")
            try:                              # a new figure, or a traceback in its place
                page.wait_for_function(NEW_FIGURE, arg=[output.element_handle(), src_before],
                                       timeout=60_000, polling=50)
            except PlaywrightTimeout:
                raise AssertionError(f"no new figure 60 s after delta {value_before} -> "
                                     f"{new_value}; the output reads:\n"
                                     f"{output.text_content()}") from None
            latency = time.perf_counter() - t0
            assert "Traceback" not in output.text_content(), \
                f"draw raised after delta={new_value}:\n{output.text_content()[-1500:]}"
            page.wait_for_function(
                """([out, old]) => out.textContent !== old
                                   && /noise index/.test(out.textContent)""",
                arg=[output.element_handle(), text_before], timeout=30_000)
            _wait(page, lambda s: s["status"] == "idle", 60, "the kernel to be idle again")
            text_after = output.text_content()
            assert readout.text_content().strip() in (new_value, new_value.rstrip("0"))
            assert image.get_attribute("src") != src_before
            assert NOISE_LINE.search(text_after) and text_after != text_before, \
                (text_before, text_after)
            tracebacks = _tracebacks(page)
            broken = page.get_by_text("Error displaying widget").count()
        except BaseException:
            page.screenshot(path=str(state / "failure.png"), full_page=True)
            print(f"screenshot: {state / 'failure.png'}, server log: {state / 'lab.log'}")
            raise
        finally:
            browser.close()
    wall = time.perf_counter() - t_start
    errors = _console_errors(console)
    with capsys.disabled():
        print(f"\n[browser] run-all {t_run:.1f} s, redraw latency {latency:.2f} s "
              f"(delta {value_before} -> {new_value}), test {wall:.1f} s; "
              f"console: {len(console)} messages, {len(errors)} errors, "
              f"{len(page_errors)} page errors")
        for kind, text in console:
            print(f"[browser]   console.{kind}: {text[:200]}")
        print(f"[browser]   before: {NOISE_LINE.search(text_before).group(0)}")
        print(f"[browser]   after:  {NOISE_LINE.search(text_after).group(0)}")
    assert not page_errors, page_errors
    assert not errors, errors
    assert tracebacks == 0, f"{tracebacks} output(s) show a traceback"
    assert broken == 0, "a widget could not be displayed"
    assert latency < REDRAW_LIMIT_S, f"redraw took {latency:.2f} s (limit {REDRAW_LIMIT_S} s)"


def _run_all(page, base, token, name):
    """Open lesson ``name``, wait for its kernel, clear and run every cell; no cell may raise."""
    page.goto(f"{base}/lab/tree/{name}?reset&token={token}")
    page.wait_for_function("() => window.jupyterapp && window.jupyterapp.shell", timeout=60_000)
    _wait(page, lambda s: s["path"] == name and s["status"] == "idle", 120,
          "the notebook and an idle kernel")
    for command in ("notebook:clear-all-cell-outputs", "notebook:run-all-cells"):
        page.evaluate("c => window.jupyterapp.commands.execute(c)", command)
    st = _wait(page, lambda s: s["counted"] == s["cells"] and s["status"] == "idle"
               and _still_idle(page), RUN_ALL_TIMEOUT_S, "every code cell to run")
    assert not st["errors"], f"cells raised: {st['errors']}"


def _tracebacks(page):
    """Outputs of the page that show a Python traceback."""
    return page.locator(".jp-OutputArea-output").filter(
        has_text="Traceback (most recent call last)").count()


def _console_errors(console):
    """The console errors of (kind, text) messages, less those in IGNORED_CONSOLE."""
    return [t for kind, t in console if kind == "error"
            and not any(re.search(p, t) for p, _ in IGNORED_CONSOLE)]


def _still_idle(page):
    """Idle twice, half a second apart (run-all queues cells one after another)."""
    page.wait_for_timeout(500)
    st = _notebook_state(page)
    return st["counted"] == st["cells"] and st["status"] == "idle"


def test_walls_lesson_menu_redraws_the_spheric2_run(lab, sync_playwright, capsys):
    """Lesson 10 top to bottom, then its set-up menu from the default to "three options": a new
    figure and the outcome line of the new run, without an error anywhere."""
    from playwright.sync_api import TimeoutError as PlaywrightTimeout
    base, token, state = lab
    console, page_errors = [], []
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, headless=True, args=CHROMIUM_ARGS)
        page = browser.new_page(viewport={"width": 1400, "height": 1000})
        try:
            page.on("console", lambda m: console.append((m.type, m.text)))
            page.on("pageerror", lambda e: page_errors.append(str(e)))
            t0 = time.perf_counter()
            _run_all(page, base, token, WALLS)
            t_run = time.perf_counter() - t0
            menu = page.locator(".widget-dropdown select").last
            box = page.locator(".widget-vbox").filter(has=menu).last
            output = box.locator(".widget-output").first
            image = output.locator("img").first
            try:
                box.scroll_into_view_if_needed(timeout=30_000)
                image.wait_for(state="visible", timeout=30_000)
            except PlaywrightTimeout:
                raise AssertionError("no set-up menu above a figure (is ISPH_TEACH_STATIC set, "
                                     "or MPLBACKEND=Agg reaching the kernel?)") from None
            src_before, text_before = image.get_attribute("src"), output.text_content()
            assert "three options" not in text_before, text_before
            t1 = time.perf_counter()
            menu.select_option("three options")
            try:
                page.wait_for_function(NEW_FIGURE, arg=[output.element_handle(), src_before],
                                       timeout=120_000, polling=50)
                page.wait_for_function(
                    "([out, old]) => out.textContent !== old"
                    " && /three options/.test(out.textContent)",
                    arg=[output.element_handle(), text_before], timeout=30_000)
            except PlaywrightTimeout:
                raise AssertionError(f"no redraw after choosing three options; the output reads:"
                                     f"\n{output.text_content()}") from None
            latency = time.perf_counter() - t1
            text_after = output.text_content()
            assert "Traceback" not in text_after, text_after[-1500:]
            assert WALLS_LINE.search(text_after), text_after
            tracebacks = _tracebacks(page)
        except BaseException:
            page.screenshot(path=str(state / "failure-walls.png"), full_page=True)
            print(f"screenshot: {state / 'failure-walls.png'}, server log: {state / 'lab.log'}")
            raise
        finally:
            browser.close()
    errors = _console_errors(console)
    with capsys.disabled():
        print(f"\n[browser] {WALLS}: run-all {t_run:.1f} s, menu redraw {latency:.2f} s; "
              f"{WALLS_LINE.search(text_after).group(0)}")
    assert not page_errors, page_errors
    assert not errors, errors
    assert tracebacks == 0, f"{tracebacks} output(s) show a traceback"
    assert latency < WALLS_REDRAW_LIMIT_S, \
        f"redraw took {latency:.2f} s (limit {WALLS_REDRAW_LIMIT_S} s)"
