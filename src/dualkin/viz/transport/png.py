"""PNG snapshots of meshcat scenes in headless Chromium (Debian package ``chromium``).

Facts checked on this machine (Chromium 156, Debian bookworm, no GPU):

* The flags ``--headless --no-sandbox --disable-gpu --disable-quic --no-first-run
  --disable-background-networking --disable-component-update --disable-sync`` plus a fresh
  ``--user-data-dir`` render meshcat's WebGL scene (Chromium falls back to SwiftShader by
  itself); adding ``--use-gl=swiftshader`` gives a **blank** page, so it is not used.
* A static page with a robot takes seconds to become complete: the panda's Collada meshes
  make a 15 MB page whose parsing blocks the page for ~4-5 s. ``chromium --screenshot``
  without ``--virtual-time-budget`` shoots before the scene exists; with a budget it
  works but is not reliable (a 500 ms budget hung until killed). :func:`render_png` therefore
  drives Chromium with Playwright (``executable_path="/usr/bin/chromium"``, never
  ``playwright install``) and waits until the viewer has *handled* every scene command —
  counted by a hook on ``MeshCat.Viewer.prototype.handle_command`` installed before the page
  runs — then two animation frames, then screenshots. ``method="cli"`` keeps the plain
  ``--screenshot`` path (virtual-time budget, process group killed on timeout).
* The live viewer page (``http://127.0.0.1:<port>/static/``) gets the scene over its
  WebSocket on connect; the same hook counts the commands.

Every browser gets a fresh profile directory (removed afterwards) and is closed in a
``finally``; no Chromium process survives a call.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import tempfile
import threading
from pathlib import Path

import numpy as np

__all__ = [
    "CHROMIUM_FLAGS",
    "Browser",
    "ChromiumNotFoundError",
    "RenderError",
    "ScenePage",
    "find_chromium",
    "read_png",
    "render_png",
    "render_png_cli",
    "snapshot_url",
]

DEFAULT_CHROMIUM = "/usr/bin/chromium"

#: flags for headless Chromium on this machine (a fresh --user-data-dir is added per launch)
CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--hide-scrollbars",
    "--mute-audio",
)

#: profile directories of dualkin's browsers start with this (tests look for leftovers)
PROFILE_PREFIX = "dualkin-chromium-"


class RenderError(RuntimeError):
    """Rendering a page to PNG failed."""


class ChromiumNotFoundError(RenderError, FileNotFoundError):
    """No Chromium executable."""


def find_chromium(executable: str | os.PathLike | None = None) -> str:
    """Path of the Chromium executable: ``executable``, else ``$DUALKIN_CHROMIUM``, else
    ``/usr/bin/chromium``, else ``chromium`` on ``PATH``. Raises
    :class:`ChromiumNotFoundError` naming the Debian package otherwise."""
    candidates = ([str(executable)] if executable is not None else
                  [os.environ.get("DUALKIN_CHROMIUM", ""), DEFAULT_CHROMIUM,
                   shutil.which("chromium") or ""])
    for c in candidates:
        if c and os.path.isfile(c) and os.access(c, os.X_OK):
            return c
    tried = ", ".join(c for c in candidates if c) or DEFAULT_CHROMIUM
    raise ChromiumNotFoundError(
        f"headless Chromium not found (tried {tried}): install the Debian package "
        f"'chromium' (apt-get install chromium)")


_HOOK_JS = r"""
(() => {
  const st = window.__dualkin = {handled: 0, failed: 0, errors: []};
  let mc;
  Object.defineProperty(window, "MeshCat", {
    configurable: true, enumerable: true,
    get() { return mc; },
    set(v) {
      mc = v;
      try {
        const proto = v.Viewer.prototype;
        if (!proto.__dualkinPatched) {
          const orig = proto.handle_command;
          proto.handle_command = function (cmd) {
            try { return orig.call(this, cmd); }
            catch (e) { st.failed++; st.errors.push(String(e)); throw e; }
            finally { st.handled++; }
          };
          proto.__dualkinPatched = true;
        }
      } catch (e) { st.errors.push("hook: " + e); }
    },
  });
})();
"""

_WAIT_JS = r"""
async ([expected, stableMs, timeoutMs]) => {
  const st = window.__dualkin;
  const t0 = performance.now();
  const sleep = ms => new Promise(r => setTimeout(r, ms));
  let last = -1, since = performance.now();
  for (;;) {
    const n = st ? st.handled : 0;
    if (n !== last) { last = n; since = performance.now(); }
    const ready = document.readyState === "complete" && typeof viewer !== "undefined";
    if (ready && expected !== null && n >= expected) break;
    if (ready && expected === null && n > 0 && performance.now() - since >= stableMs) break;
    if (performance.now() - t0 > timeoutMs) {
      return {timeout: true, handled: n, failed: st ? st.failed : 0,
              errors: st ? st.errors : []};
    }
    await sleep(50);
  }
  viewer.set_dirty();
  await new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)));
  return {timeout: false, handled: st.handled, failed: st.failed, errors: st.errors};
}
"""

_HIDE_CONTROLS_CSS = ".dg { display: none !important; }"


def _import_playwright():
    try:
        from playwright.sync_api import sync_playwright
    except ImportError as exc:
        raise RenderError("the Python package 'playwright' is needed for this "
                          "(pip install playwright; its browser download is not needed: "
                          "Debian's chromium is used)") from exc
    return sync_playwright


class _SharedPlaywright:
    """One Playwright driver per thread, shared by every open :class:`Browser` of the thread
    (Playwright's sync API refuses a second ``sync_playwright().start()`` while one runs:
    "using Playwright Sync API inside the asyncio loop"); stopped with the last browser."""

    _local = threading.local()

    @classmethod
    def acquire(cls):
        st = cls._local
        if getattr(st, "count", 0) == 0:
            st.pw = _import_playwright()().start()
            st.count = 0
        st.count += 1
        return st.pw

    @classmethod
    def active(cls) -> bool:
        return getattr(cls._local, "count", 0) > 0

    @classmethod
    def release(cls) -> None:
        st = cls._local
        st.count -= 1
        if st.count == 0:
            pw, st.pw = st.pw, None
            pw.stop()


def _in_event_loop() -> bool:
    import asyncio

    try:
        asyncio.get_running_loop()
    except RuntimeError:
        return False
    return True


def _target_url(target) -> str:
    s = str(target)
    if s.startswith(("http://", "https://", "file://")):
        return s
    p = Path(s)
    if not p.is_file():
        raise FileNotFoundError(f"no such HTML file: {p}")
    return p.resolve().as_uri()


class ScenePage:
    """A meshcat page loaded in a :class:`Browser` (after every scene command is handled).

    ``requests``: URLs of non-``data:``/``file:`` requests the page made; ``errors``: page
    errors and console errors; ``status``: the handled/failed command counts.
    """

    def __init__(self, page, status: dict, requests: list, errors: list):
        self.page = page
        self.status = status
        self.requests = requests
        self.errors = errors

    @property
    def handled(self) -> int:
        """Scene commands the page's viewer has handled so far."""
        return int(self.page.evaluate("() => window.__dualkin.handled"))

    def wait_for_commands(self, total: int, timeout: float = 30.0) -> None:
        """Wait until the viewer has handled ``total`` commands (e.g. live updates sent after
        the load), then for a render."""
        self.page.wait_for_function(f"() => window.__dualkin.handled >= {int(total)}",
                                    timeout=timeout * 1000)
        self.frame()

    def evaluate(self, js: str, arg=None):
        return self.page.evaluate(js, arg)

    def frame(self) -> None:
        """Mark the scene dirty and wait for two animation frames (a render)."""
        self.page.evaluate("""async () => { viewer.set_dirty();
            await new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r))); }""")

    def seek(self, time_s: float) -> None:
        """Pause the animation and show it at ``time_s`` seconds."""
        # an animation loaded with play=False has inactive actions: activate them paused
        self.page.evaluate("""t => { const an = viewer.animator; an.pause();
            for (const a of an.actions) { if (!a.isScheduled()) a.play(); a.paused = true; }
            an.seek(t); }""", float(time_s))
        self.frame()

    # three.js world = meshcat world rotated by -90 degrees about x (meshcat's scene root
    # is rotated so that z is up): convert back with the inverse of the scene's matrix.
    _TO_MESHCAT_JS = """const T = MeshCat.THREE; viewer.scene.updateMatrixWorld(true);
        const m = viewer.scene.matrixWorld;
        const inv = m.invert ? m.clone().invert() : new T.Matrix4().getInverse(m);"""

    def camera_world_position(self) -> np.ndarray:
        """The rendering camera's position in meshcat's world frame (z up)."""
        return np.array(self.page.evaluate("() => {" + self._TO_MESHCAT_JS + """
            viewer.camera.updateMatrixWorld(true);
            const p = new T.Vector3().setFromMatrixPosition(viewer.camera.matrixWorld);
            return p.applyMatrix4(inv).toArray(); }"""))

    def world_box(self, path: str):
        """Bounding box ``(min (3,), max (3,))`` of a scene node in meshcat's world frame
        (``path`` like ``/dualkin/overlays/x``), or None when empty."""
        js = "p => {" + self._TO_MESHCAT_JS + """
            const node = viewer.scene_tree.find(p.split('/').filter(x => x));
            const b = new T.Box3().setFromObject(node.object);
            if (b.isEmpty()) return null;
            const out = new T.Box3();
            for (const x of [b.min.x, b.max.x]) for (const y of [b.min.y, b.max.y])
              for (const z of [b.min.z, b.max.z])
                out.expandByPoint(new T.Vector3(x, y, z).applyMatrix4(inv));
            return [out.min.toArray(), out.max.toArray()]; }"""
        box = self.page.evaluate(js, path)
        return None if box is None else (np.array(box[0]), np.array(box[1]))

    def set_visible(self, path: str, visible: bool) -> None:
        """Send a ``visible`` property command to the page's viewer (as meshcat would)."""
        self.page.evaluate("([p, v]) => viewer.handle_command("
                           "{type: 'set_property', path: p, property: 'visible', value: v})",
                           [path, bool(visible)])
        self.frame()

    def screenshot(self, png_path) -> Path:
        png_path = Path(png_path)
        _check_writable(png_path)
        self.page.screenshot(path=str(png_path))
        return png_path


def _check_writable(path: Path) -> None:
    parent = path.resolve().parent
    if not parent.is_dir():
        raise OSError(f"cannot write {path}: directory {parent} does not exist")
    if not os.access(parent, os.W_OK):
        raise OSError(f"cannot write {path}: directory {parent} is not writable")


class Browser:
    """Headless Chromium driven by Playwright, with a fresh profile directory.

    ``with Browser(width=800, height=600) as b: b.load("scene.html").screenshot("a.png")``.
    One browser can load several pages (each ``load`` opens a new tab).
    """

    def __init__(self, width: int = 800, height: int = 600, *, timeout: float = 60.0,
                 executable: str | None = None, hide_controls: bool = True,
                 extra_args: tuple[str, ...] = ()):
        self.width, self.height = int(width), int(height)
        self.timeout = float(timeout)
        self.hide_controls = hide_controls
        self.executable = find_chromium(executable)
        _import_playwright()
        self._profile = tempfile.mkdtemp(prefix=PROFILE_PREFIX)
        self._pw = None
        self._context = None
        try:
            self._pw = _SharedPlaywright.acquire()
            self._context = self._pw.chromium.launch_persistent_context(
                self._profile, executable_path=self.executable, headless=True,
                args=list(CHROMIUM_FLAGS) + list(extra_args),
                viewport={"width": self.width, "height": self.height},
                timeout=self.timeout * 1000)
        except BaseException as exc:
            self.close()
            if isinstance(exc, Exception) and not isinstance(exc, RenderError):
                raise RenderError(f"could not start {self.executable}: {exc}") from exc
            raise

    def load(self, target, *, expected_commands: int | None = None,
             stable_ms: int = 1000) -> ScenePage:
        """Open a static HTML file (path or URL) or the live viewer URL and wait until the
        viewer has handled ``expected_commands`` scene commands (default: the count in a
        static file; for a URL, until no command arrived for ``stable_ms``)."""
        url = _target_url(target)
        if expected_commands is None and url.startswith("file://"):
            from .static_html import count_scene_commands

            expected_commands = count_scene_commands(
                Path(url[len("file://"):]).read_text(encoding="utf-8"))
        page = self._context.new_page()
        page.set_default_timeout(self.timeout * 1000)
        requests: list[str] = []
        errors: list[str] = []
        page.on("request", lambda r: requests.append(r.url)
                if not r.url.startswith(("data:", "file:")) else None)
        page.on("pageerror", lambda e: errors.append(f"pageerror: {e}"))
        page.on("console", lambda m: errors.append(f"console.{m.type}: {m.text}")
                if m.type == "error" else None)
        page.add_init_script(_HOOK_JS)
        page.goto(url, wait_until="load", timeout=self.timeout * 1000)
        if self.hide_controls:
            page.add_style_tag(content=_HIDE_CONTROLS_CSS)
        status = page.evaluate(_WAIT_JS, [expected_commands, stable_ms, self.timeout * 1000])
        if status.get("timeout"):
            raise RenderError(
                f"{url}: the viewer handled {status['handled']} of "
                f"{expected_commands if expected_commands is not None else '?'} scene commands "
                f"within {self.timeout:g} s; errors: {status.get('errors') or errors}")
        return ScenePage(page, status, requests, errors)

    def close(self) -> None:
        try:
            if self._context is not None:
                self._context.close()
        finally:
            self._context = None
            try:
                if self._pw is not None:
                    _SharedPlaywright.release()
            finally:
                self._pw = None
                shutil.rmtree(self._profile, ignore_errors=True)

    def __enter__(self) -> Browser:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def render_png(html_path, png_path, width: int = 800, height: int = 600,
               timeout: float = 60.0, *, method: str = "auto", executable: str | None = None,
               hide_controls: bool = True, animation_time: float | None = None) -> Path:
    """Render a static meshcat HTML file to a PNG of ``width`` × ``height`` pixels.

    ``method="playwright"`` (default when the package is importable) waits for every scene
    command to be handled; ``"cli"`` uses ``chromium --screenshot`` with a virtual-time
    budget (no control of the animation time nor of the GUI overlay). Raises
    :class:`ChromiumNotFoundError` when Chromium is missing, :class:`RenderError` on
    timeouts.
    """
    html_path, png_path = Path(html_path), Path(png_path)
    if not html_path.is_file():
        raise FileNotFoundError(f"no such HTML file: {html_path}")
    _check_writable(png_path)
    if method == "auto":
        # Playwright's sync API refuses to run inside a running asyncio loop (Jupyter)
        # (an open Browser's own driver loop is fine: it is shared)
        method = "cli" if _in_event_loop() and not _SharedPlaywright.active() else "playwright"
        try:
            _import_playwright()
        except RenderError:
            method = "cli"
    if method == "cli":
        if animation_time is not None:
            raise ValueError("animation_time needs method='playwright'")
        return render_png_cli(html_path, png_path, width, height, timeout,
                              executable=executable)
    if method != "playwright":
        raise ValueError(f"method must be 'auto', 'playwright' or 'cli', got {method!r}")
    with Browser(width, height, timeout=timeout, executable=executable,
                 hide_controls=hide_controls) as browser:
        page = browser.load(html_path)
        if animation_time is not None:
            page.seek(animation_time)
        return page.screenshot(png_path)


def render_png_cli(html_path, png_path, width: int = 800, height: int = 600,
                   timeout: float = 60.0, *, executable: str | None = None,
                   virtual_time_budget_ms: int = 8000) -> Path:
    """``chromium --headless --screenshot`` of a static page (no Playwright needed)."""
    exe = find_chromium(executable)
    html_path, png_path = Path(html_path), Path(png_path).resolve()
    _check_writable(png_path)
    profile = tempfile.mkdtemp(prefix=PROFILE_PREFIX)
    cmd = [exe, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", f"--window-size={width},{height}",
           f"--virtual-time-budget={int(virtual_time_budget_ms)}", f"--screenshot={png_path}",
           html_path.resolve().as_uri()]
    if png_path.exists():
        png_path.unlink()
    proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, start_new_session=True)
    try:
        _, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        _, err = b"", b""
        raise RenderError(f"chromium did not finish the screenshot of {html_path} within "
                          f"{timeout:g} s") from None
    finally:
        # the browser's helper processes share its process group: end them all
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        proc.wait()
        if proc.stderr is not None:
            proc.stderr.close()
        shutil.rmtree(profile, ignore_errors=True)
    if proc.returncode != 0 or not png_path.is_file():
        tail = err.decode("utf-8", "replace")[-1500:] if err else ""
        raise RenderError(f"chromium exited with status {proc.returncode} without writing "
                          f"{png_path}: {tail}")
    return png_path


def snapshot_url(url: str, png_path, width: int = 800, height: int = 600,
                 timeout: float = 60.0, *, expected_commands: int | None = None,
                 executable: str | None = None, hide_controls: bool = True) -> Path:
    """Screenshot of a live meshcat viewer page (e.g. ``Viewer.url``)."""
    with Browser(width, height, timeout=timeout, executable=executable,
                 hide_controls=hide_controls) as browser:
        return browser.load(url, expected_commands=expected_commands).screenshot(png_path)


def read_png(path) -> np.ndarray:
    """(H, W, 3) uint8 RGB pixels of a PNG (Pillow, a meshcat dependency)."""
    from PIL import Image

    with Image.open(path) as im:
        return np.asarray(im.convert("RGB"))

