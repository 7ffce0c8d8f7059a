"""Open lessons in JupyterLab in a real (headless) Chromium and check that they work there.

For each lesson it checks what a student does first: open the notebook, Run > Run All
Cells, and move a slider.

1. JupyterLab starts on localhost (a free port, a random token) with a temporary copy of
   ``lessons/source`` as its root, its own settings, workspace and runtime folders, and
   ``PYVISTA_OFF_SCREEN=true``; matplotlib stays inline.
2. Chromium (``/usr/bin/chromium``, Debian's package; driven by playwright, which never
   downloads a browser here) opens the notebook and clicks Run > Run All Cells in the
   menu bar. The test waits until every code cell has an execution count and the kernel
   is idle; an error output in any cell fails it at once, naming the cell.
3. In the cell chosen by ``LESSON:PATTERN`` (the first code cell whose source matches
   the regular expression; without one, the first that makes a ``...Slider(``) it drags
   the handle of the first ipywidgets slider with the mouse, by 30 % of its track
   towards the farther end, and waits until the slider's readout and the picture in the
   widget's output have both changed and the kernel is idle again.
4. Every console message of type ``error`` and every uncaught page error fails the test
   (see ``HARMLESS_CONSOLE_ERRORS`` for the only ones ignored).
5. It scrolls that cell into view and saves a screenshot of the window,
   ``docs/browser-<lesson>-<what>.png``.

JupyterLab and its kernels are shut down in every case (each lesson's kernel from its
page when the lesson is done, any left through the REST API, then the server; its process
group is killed if it does not stop). Exit status 0
when every check passes, 1 with a message naming the failed check otherwise.

    .venv/bin/python tools/browser_test.py                 # the two default lessons
    .venv/bin/python tools/browser_test.py --widget "04_marching_cubes:def brain_at" --no-3d
    .venv/bin/python tools/browser_test.py --no-screenshots

Needs ``pip install 'volvis[browser]'`` (playwright) and the ``chromium`` package.
"""
from __future__ import annotations

import argparse
import json
import os
import re
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import urllib.error
import urllib.request
from dataclasses import dataclass
from pathlib import Path

T0 = time.perf_counter()
ROOT = Path(__file__).resolve().parents[1]
LESSONS = ROOT / "lessons" / "source"
CHROMIUM = "/usr/bin/chromium"

#: A lesson with a slider whose figure is drawn by matplotlib, and one whose slider
#: redraws a 3D picture rendered by pyvista.
DEFAULT_WIDGET = "03_marching_squares:def show_level"
DEFAULT_3D = "04_marching_cubes:def brain_at"

#: Console errors that are not the lesson's fault, each matched in full. Empty: nothing
#: is ignored so far; add an entry only with a comment saying why it is harmless.
HARMLESS_CONSOLE_ERRORS: tuple[re.Pattern, ...] = ()

VIEWPORT = {"width": 1280, "height": 900}


class Failure(Exception):
    """A check failed; the message says which and why."""


class ServerFailure(Failure):
    """JupyterLab itself did not start; its log says why."""


@dataclass(frozen=True)
class Target:
    path: Path        # the notebook
    cell: re.Pattern  # picks the code cell with the slider
    what: str         # the screenshot's name: docs/browser-<lesson>-<what>.png

    @property
    def lesson(self) -> str:
        return self.path.stem

    @classmethod
    def parse(cls, spec: str, what: str, folder: Path) -> Target:
        lesson, _, pattern = spec.partition(":")
        path = folder / f"{lesson.removesuffix('.ipynb')}.ipynb"
        if not path.is_file():
            names = ", ".join(p.stem for p in sorted(folder.glob("*.ipynb")))
            raise SystemExit(f"error: no lesson {lesson!r} in {folder} (there are: {names})")
        try:
            cell = re.compile(pattern or r"Slider\(")
        except re.error as exc:
            raise SystemExit(
                f"error: cell pattern {pattern!r} is not a regular expression: {exc}") from exc
        return cls(path, cell, what)


def log(message: str) -> None:
    print(f"[{time.perf_counter() - T0:6.1f} s] {message}", flush=True)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


# ----------------------------------------------------------------------------- JupyterLab

class Lab:
    """A JupyterLab server of its own on localhost, stopped by :meth:`stop`."""

    def __init__(self, notebooks: list[Path], tmp: Path):
        self.port = free_port()
        self.token = secrets.token_hex(16)
        self.base = f"http://127.0.0.1:{self.port}"
        root = tmp / "lessons"
        root.mkdir()
        for path in notebooks:
            shutil.copy(path, root)
        settings = tmp / "settings"
        # No news or update checks (they would ask the internet and pop up a toast).
        notification = settings / "@jupyterlab" / "apputils-extension"
        notification.mkdir(parents=True)
        (notification / "notification.jupyterlab-settings").write_text(
            json.dumps({"fetchNews": "false", "checkForUpdates": False}))
        env = dict(os.environ, PYVISTA_OFF_SCREEN="true",
                   JUPYTER_CONFIG_DIR=str(tmp / "config"),
                   JUPYTER_RUNTIME_DIR=str(tmp / "runtime"),
                   IPYTHONDIR=str(tmp / "ipython"))
        env.pop("MPLBACKEND", None)      # the Makefile's Agg would hide inline figures
        self.log_path = tmp / "jupyterlab.log"
        self._log = open(self.log_path, "wb")
        cmd = [sys.executable, "-m", "jupyterlab", "--no-browser",
               "--ip=127.0.0.1", f"--port={self.port}", "--port-retries=0",
               f"--IdentityProvider.token={self.token}", f"--ServerApp.root_dir={root}",
               f"--LabApp.user_settings_dir={settings}",
               f"--LabApp.workspaces_dir={tmp / 'workspaces'}",
               # window.jupyterapp: the test reads cells' outputs from the notebook model
               "--LabApp.expose_app_in_browser=True"]
        if os.geteuid() == 0:
            cmd.append("--allow-root")       # CI's containers run as root
        # its own process group, so that its kernels can be stopped with it
        self.proc = subprocess.Popen(cmd, cwd=root, env=env, stdout=self._log,
                                     stderr=subprocess.STDOUT, start_new_session=True)

    def api(self, path: str, method: str = "GET", timeout: float = 5.0):
        request = urllib.request.Request(f"{self.base}{path}", method=method,
                                         headers={"Authorization": f"token {self.token}"})
        with urllib.request.urlopen(request, timeout=timeout) as response:
            body = response.read()
        return json.loads(body) if body else None

    def wait_ready(self, timeout: float) -> None:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                raise ServerFailure(f"JupyterLab exited with status {self.proc.returncode} "
                                    "(its log is below)")
            try:
                self.api("/api/status", timeout=2.0)
                return
            except (urllib.error.URLError, ConnectionError, TimeoutError):
                time.sleep(0.3)
        raise ServerFailure(f"JupyterLab did not answer within {timeout:.0f} s (its log is below)")

    def url(self, notebook: str) -> str:
        # a workspace of its own per notebook: JupyterLab does not reopen the previous one
        return (f"{self.base}/lab/workspaces/browser-test-{notebook}/tree/{notebook}.ipynb"
                f"?token={self.token}")

    def tail(self, lines: int = 30) -> str:
        if not self._log.closed:
            self._log.flush()
        text = self.log_path.read_text(errors="replace").splitlines()
        return "\n".join(text[-lines:])

    def shutdown_kernels(self) -> None:
        try:
            for kernel in self.api("/api/kernels"):
                self.api(f"/api/kernels/{kernel['id']}", method="DELETE", timeout=10.0)
        except (urllib.error.URLError, ConnectionError, TimeoutError, ValueError) as exc:
            log(f"could not shut the kernels down through the API ({exc}); "
                "they stop with the server")

    def stop(self) -> None:
        if self.proc.poll() is None:
            self.shutdown_kernels()
            try:
                self.api("/api/shutdown", method="POST")
            except (urllib.error.URLError, ConnectionError, TimeoutError):
                pass
            try:
                self.proc.wait(timeout=15)
            except subprocess.TimeoutExpired:
                log("JupyterLab did not stop within 15 s: terminating its process group")
                os.killpg(self.proc.pid, signal.SIGTERM)
                try:
                    self.proc.wait(timeout=5)
                except subprocess.TimeoutExpired:
                    os.killpg(self.proc.pid, signal.SIGKILL)
                    self.proc.wait()
        # kernels left behind in the server's group (none after a clean shutdown)
        try:
            os.killpg(self.proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        self._log.close()


# ----------------------------------------------------------------------------- the page

# JavaScript run in the page; `panel` is the notebook JupyterLab shows.
JS_PANEL = """
() => {
  const app = window.jupyterapp;
  const panel = app && app.shell.currentWidget;
  return !!(panel && panel.content && panel.context && panel.context.isReady &&
            panel.sessionContext.session && panel.sessionContext.session.kernel &&
            panel.sessionContext.kernelDisplayStatus === 'idle' &&
            panel.content.widgets.length > 0);
}
"""

# How far Run All Cells has come: code cells with an execution count, cells still running
# or queued (Run All Cells clears every count and marks every cell running at once),
# error outputs (with the cell's index), the kernel's status.
JS_PROGRESS = """
() => {
  const panel = window.jupyterapp.shell.currentWidget;
  const cells = panel.content.widgets.map(w => w.model);
  const code = cells.map((m, i) => [m, i]).filter(([m]) => m.type === 'code');
  const errors = [];
  for (const [m, i] of code) {
    for (const out of m.outputs.toJSON()) {
      if (out.output_type === 'error') errors.push({cell: i, ename: out.ename, evalue: out.evalue});
    }
  }
  const waiting = code.find(([m]) => m.executionCount === null);
  return {status: panel.sessionContext.kernelDisplayStatus,
          waiting: waiting
            ? [waiting[1], waiting[0].sharedModel.getSource().split('\\n')[0]] : null,
          done: code.filter(([m]) => m.executionCount !== null).length,
          running: code.filter(([m]) => m.executionState === 'running').length,
          total: code.length, errors: errors};
}
"""

# Records every error the kernel reports, also those outside any cell's output: an
# exception in a widget's callback (an observe() handler) reaches JupyterLab's log
# console only, and the picture just stays as it was.
JS_RECORD_KERNEL_ERRORS = """
() => {
  const panel = window.jupyterapp.shell.currentWidget;
  window.browserTestKernelErrors = [];
  panel.sessionContext.iopubMessage.connect((_, msg) => {
    if (msg.header.msg_type === 'error') {
      window.browserTestKernelErrors.push({ename: msg.content.ename, evalue: msg.content.evalue,
                                           during: msg.parent_header.msg_type});
    }
  });
}
"""

# Marks the first code cell whose source matches and scrolls it into view.
JS_MARK_CELL = """
async ([pattern]) => {
  const panel = window.jupyterapp.shell.currentWidget;
  const nb = panel.content;
  const re = new RegExp(pattern);
  const index = nb.widgets.findIndex(w => w.model.type === 'code' &&
                                          re.test(w.model.sharedModel.getSource()));
  if (index < 0) return -1;
  document.querySelectorAll('[data-browser-test]').forEach(
      n => n.removeAttribute('data-browser-test'));
  await nb.scrollToItem(index, 'start');
  nb.widgets[index].node.setAttribute('data-browser-test', 'target');
  return index;
}
"""

# The state of the marked cell's widgets: its slider's readout and a fingerprint of the
# pixels of its widget pictures (those in an Output widget, as interact() draws them, and
# Image widgets, which show blob: URLs that change even when the picture does not).
JS_WIDGET_STATE = """
() => {
  const cell = document.querySelector('[data-browser-test=target]');
  if (!cell) return {picture: null, complete: false, readout: null, stderr: []};
  const readout = cell.querySelector('.widget-slider .widget-readout');
  const imgs = [...cell.querySelectorAll('.widget-output img, img.widget-image')];
  const complete = imgs.length > 0 && imgs.every(i => i.complete && i.naturalWidth > 0);
  let picture = null;
  if (complete) {
    picture = imgs.map(img => {
      const canvas = document.createElement('canvas');
      canvas.width = img.naturalWidth;
      canvas.height = img.naturalHeight;
      const ctx = canvas.getContext('2d');
      ctx.drawImage(img, 0, 0);
      const data = ctx.getImageData(0, 0, canvas.width, canvas.height).data;
      let hash = 0x811c9dc5;                                 // FNV-1a, 32 bits
      for (let k = 0; k < data.length; k++) hash = Math.imul(hash ^ data[k], 0x01000193) >>> 0;
      return `${canvas.width}x${canvas.height}:${hash.toString(16)}`;
    }).join(' ');
  }
  const stderr = [...cell.querySelectorAll(
      '.widget-output [data-mime-type="application/vnd.jupyter.stderr"]')].map(n => n.textContent);
  return {picture: picture, complete: complete,
          readout: readout
            ? (readout.value !== undefined ? readout.value : readout.textContent) : null,
          stderr: stderr};
}
"""

# The same once the pictures have loaded, else null.
JS_WIDGET_PICTURE = (f"() => {{ const s = ({JS_WIDGET_STATE.strip()})();"
                     " return s.complete ? s : null; }")

# Scrolls the marked cell so that the slider sits a little below the top of the window,
# with the end of the cell's code above it.
JS_SCROLL_TO_WIDGET = """
() => {
  const cell = document.querySelector('[data-browser-test=target]');
  const box = cell.querySelector('.widget-interact') || cell.querySelector('.jp-OutputArea');
  let scroller = box.parentElement;
  while (scroller && !(scroller.scrollHeight > scroller.clientHeight &&
                       getComputedStyle(scroller).overflowY !== 'visible')) {
    scroller = scroller.parentElement;
  }
  const top = box.getBoundingClientRect().top - scroller.getBoundingClientRect().top;
  scroller.scrollTop += top - 120;
  return scroller.scrollTop;
}
"""


def wait_for(page, js: str, arg=None, *, timeout: float, what: str, poll: float = 0.5):
    """Evaluate ``js`` until it returns something truthy; Failure after ``timeout`` s."""
    deadline = time.monotonic() + timeout
    while True:
        value = page.evaluate(js, arg)
        if value:
            return value
        if time.monotonic() > deadline:
            raise Failure(f"timed out after {timeout:.0f} s waiting for {what}")
        time.sleep(poll)


def menu(page, *labels: str) -> None:
    """Click through the menu bar: ``menu(page, "Run", "Run All Cells")``."""
    first, *rest = labels
    page.locator(".lm-MenuBar-itemLabel", has_text=re.compile(f"^{re.escape(first)}$")).click()
    for label in rest:
        page.locator(".lm-Menu:visible .lm-Menu-itemLabel",
                     has_text=re.compile(f"^{re.escape(label)}$")).first.click()


def run_all_cells(page, target: Target, timeout: float) -> dict:
    menu(page, "Run", "Run All Cells")
    deadline = time.monotonic() + timeout
    finished_once = False         # the kernel is idle for a moment between two cells
    while True:
        progress = page.evaluate(JS_PROGRESS)
        if progress["errors"]:
            e = progress["errors"][0]
            raise Failure(f"{target.lesson}: cell {e['cell']} raised {e['ename']}: {e['evalue']}")
        finished = (progress["done"] == progress["total"] and progress["running"] == 0
                    and progress["status"] == "idle")
        if finished and finished_once:
            return progress
        finished_once = finished
        if time.monotonic() > deadline:
            raise Failure(f"{target.lesson}: Run All Cells did not finish within {timeout:.0f} s: "
                          f"{progress['done']} of {progress['total']} code cells ran, "
                          f"kernel {progress['status']}; the first cell not run is cell "
                          f"{progress['waiting'][0]}: {progress['waiting'][1]!r}")
        time.sleep(0.5)


def drag_slider(page, target: Target, fraction: float = 0.3) -> None:
    """Drag the handle by ``fraction`` of the track, towards the end farther away."""
    handle = page.locator("[data-browser-test=target] .widget-slider .noUi-handle").first
    track = page.locator("[data-browser-test=target] .widget-slider .noUi-target").first
    if handle.count() == 0:
        raise Failure(f"{target.lesson}: the cell matching /{target.cell.pattern}/ shows no slider")
    handle.scroll_into_view_if_needed()
    h, t = handle.bounding_box(), track.bounding_box()
    if h is None or t is None:
        raise Failure(f"{target.lesson}: the slider is not visible")
    x, y = h["x"] + h["width"] / 2, h["y"] + h["height"] / 2
    page.mouse.move(x, y)
    page.mouse.down()
    direction = 1 if x < t["x"] + t["width"] / 2 + 1 else -1
    page.mouse.move(x + direction * fraction * t["width"], y, steps=8)
    page.mouse.up()


def console_problem(kind: str, text: str) -> str | None:
    if any(p.fullmatch(text) for p in HARMLESS_CONSOLE_ERRORS):
        return None
    return f"{kind}: {text}"


def check_lesson(browser, lab: Lab, target: Target, *, timeout: float, shots: Path | None,
                 problems: list) -> None:
    """Open the lesson in a page of its own, run the checks; its kernel is shut down after."""
    page = browser.new_page(viewport=VIEWPORT)
    where = target.lesson
    page.on("console", lambda m: m.type == "error" and problems.append(console_problem(
        f"{where}: console error" + (f" ({m.location['url']})" if m.location.get("url") else ""),
        m.text)))
    page.on("pageerror", lambda e: problems.append(
        console_problem(f"{where}: uncaught page error", str(e))))
    try:
        _check_lesson(page, lab, target, timeout=timeout, shots=shots)
    finally:
        # as a student does with Kernel > Shut Down Kernel: frees the CPU for the next lesson
        try:
            page.evaluate("async () => { const p = window.jupyterapp.shell.currentWidget;"
                          " if (p && p.sessionContext) await p.sessionContext.shutdown(); }")
        except Exception as exc:  # noqa: BLE001 the page may be gone; Lab.stop() stops the kernel then
            log(f"{where}: could not shut its kernel down from the page ({exc})")
        page.close()


def kernel_status(page) -> str:
    return page.evaluate("() => window.jupyterapp.shell.currentWidget"
                         ".sessionContext.kernelDisplayStatus")


def _check_lesson(page, lab: Lab, target: Target, *, timeout: float, shots: Path | None) -> None:
    name = target.lesson
    t = time.perf_counter()
    page.goto(lab.url(name))
    wait_for(page, JS_PANEL, timeout=60, what=f"{name}.ipynb to open with an idle kernel")
    log(f"{name}: open, kernel idle")
    page.evaluate(JS_RECORD_KERNEL_ERRORS)
    progress = run_all_cells(page, target, timeout)
    log(f"{name}: Run All Cells: {progress['total']} code cells ran without errors "
        f"({time.perf_counter() - t:.1f} s)")

    index = page.evaluate(JS_MARK_CELL, [target.cell.pattern])
    if index < 0:
        raise Failure(f"{name}: no code cell matches /{target.cell.pattern}/")
    before = wait_for(page, JS_WIDGET_PICTURE, timeout=30,
                      what=f"{name}: a widget picture in cell {index}")
    if before["readout"] is None:
        raise Failure(f"{name}: cell {index} shows a widget picture but no slider")

    drag_slider(page, target)
    # Done when the readout and the picture differ and the kernel is idle; then once more
    # after a second, as the kernel may still be handling the last drag event.
    deadline = time.monotonic() + 60
    settled = False
    while True:
        now = page.evaluate(JS_WIDGET_STATE)
        for e in page.evaluate("() => window.browserTestKernelErrors"):
            where = "in a widget callback" if e["during"] == "comm_msg" else f"in a {e['during']}"
            raise Failure(f"{name}: after the slider moved, the kernel raised {e['ename']}: "
                          f"{e['evalue']} ({where})")
        if now["stderr"]:
            raise Failure(f"{name}: the widget's output shows an error:\n"
                          + "\n".join(now["stderr"])[-2000:])
        if (now["complete"] and now["readout"] != before["readout"]
                and now["picture"] != before["picture"] and kernel_status(page) == "idle"):
            if settled:
                break
            settled = True
            time.sleep(1.0)
            continue
        settled = False
        if time.monotonic() > deadline:
            raise Failure(f"{name}: 60 s after dragging the slider in cell {index} (readout "
                          f"{before['readout']!r} -> {now['readout']!r}) the picture "
                          + ("has not changed" if now["picture"] == before["picture"]
                             else "has not finished drawing"))
        time.sleep(0.3)
    errors = page.evaluate(JS_PROGRESS)["errors"]
    if errors:
        e = errors[0]
        raise Failure(f"{name}: after the slider moved, cell {e['cell']} shows "
                      f"{e['ename']}: {e['evalue']}")
    log(f"{name}: slider in cell {index} moved {before['readout']} -> {now['readout']}; "
        f"the picture changed ({before['picture']} -> {now['picture']})")

    if shots is not None:
        page.evaluate(JS_SCROLL_TO_WIDGET)
        page.wait_for_timeout(500)
        path = shots / f"browser-{name}-{target.what}.png"
        page.screenshot(path=str(path))
        log(f"{name}: screenshot {path.relative_to(ROOT) if path.is_relative_to(ROOT) else path}")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--widget", default=DEFAULT_WIDGET, metavar="LESSON[:PATTERN]",
                        help="a lesson and the cell (regex on its source) whose slider is "
                             "moved; screenshot browser-LESSON-slider.png "
                             f"(default {DEFAULT_WIDGET})")
    parser.add_argument("--view-3d", default=DEFAULT_3D, metavar="LESSON[:PATTERN]",
                        help="a lesson and the cell with a slider over a 3D picture; "
                             f"screenshot browser-LESSON-3d.png (default {DEFAULT_3D})")
    parser.add_argument("--no-3d", action="store_true", help="test the --widget lesson only")
    parser.add_argument("--lessons", type=Path, default=LESSONS, metavar="DIR",
                        help="where the notebooks are (default lessons/source; "
                             "a temporary copy is opened)")
    parser.add_argument("--screenshots", type=Path, default=ROOT / "docs", metavar="DIR",
                        help="where the screenshots go (default docs/)")
    parser.add_argument("--no-screenshots", action="store_true")
    parser.add_argument("--timeout", type=float, default=300.0,
                        help="seconds Run All Cells may take per lesson (default 300)")
    parser.add_argument("--chromium", default=CHROMIUM, help=f"the browser (default {CHROMIUM})")
    args = parser.parse_args(argv)

    folder = args.lessons.resolve()
    targets = [Target.parse(args.widget, "slider", folder)]
    if not args.no_3d:
        targets.append(Target.parse(args.view_3d, "3d", folder))
    shots = None if args.no_screenshots else args.screenshots.resolve()
    if shots is not None:
        shots.mkdir(parents=True, exist_ok=True)
    if not Path(args.chromium).exists():
        raise SystemExit(f"error: no browser at {args.chromium} (apt-get install chromium)")
    try:
        from playwright.sync_api import Error as PlaywrightError
        from playwright.sync_api import sync_playwright
    except ImportError:
        raise SystemExit(
            "error: playwright is not installed (pip install 'volvis[browser]')") from None

    # killed by a CI timeout: leave through the finally blocks that stop JupyterLab
    signal.signal(signal.SIGTERM, lambda signum, frame: sys.exit(128 + signum))
    problems: list[str] = []
    passed: list[str] = []
    server_log = ""
    with tempfile.TemporaryDirectory(prefix="volvis-browser-") as tmp:
        lab = Lab([t.path for t in targets], Path(tmp))
        try:
            lab.wait_ready(timeout=60)
            log(f"JupyterLab answers on port {lab.port}")
            with sync_playwright() as pw:
                # Chromium's sandbox refuses to start as root (CI's containers)
                browser = pw.chromium.launch(
                    executable_path=args.chromium, headless=True,
                    args=["--no-sandbox"] if os.geteuid() == 0 else [])
                try:
                    for target in targets:
                        check_lesson(browser, lab, target, timeout=args.timeout, shots=shots,
                                     problems=problems)
                        passed.append(target.lesson)
                finally:
                    browser.close()
        except Failure as exc:
            problems.insert(0, str(exc))
            if isinstance(exc, ServerFailure):
                server_log = lab.tail()
        except PlaywrightError as exc:
            problems.insert(0, f"browser: {exc}")
        finally:
            lab.stop()
            log("JupyterLab stopped")
        problems = [p for p in problems if p is not None]
    if server_log:
        print(f"\nJupyterLab's log (the last lines):\n{server_log}", file=sys.stderr)

    elapsed = time.perf_counter() - T0
    if problems:
        print(f"\nbrowser test FAILED after {elapsed:.1f} s:", file=sys.stderr)
        for p in problems:
            print(f"  - {p}", file=sys.stderr)
        return 1
    print(f"\nbrowser test passed in {elapsed:.1f} s: {', '.join(passed)} "
          "(all cells ran, slider moved, picture changed, no console errors)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
