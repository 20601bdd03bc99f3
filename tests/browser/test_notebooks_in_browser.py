"""Every numbered notebook opened as a reader would: JupyterLab in headless Chromium.

JupyterLab runs on 127.0.0.1 with a token, on copies of the notebooks (so nothing the browser does
can save over them) beside a link to ``figures/``. Playwright drives Debian's Chromium
(``/usr/bin/chromium``, or ``$CHROMIUM``); without it the test skips and says how to install it.
For each notebook it checks that no output is an error or a warning, that every cell that draws
shows an image, that the browser saw no 404, that the notebook is not marked modified once its
kernel is idle, and that the controls of 02 and 06 render as widgets. In notebook 02 it then runs
every cell (JupyterLab's "Run All Cells") and moves a slider of the interactive control with the
keyboard: its output must redraw an image and show no error, as the widgets must keep working after
*Run All* (quick mode, ``SOFTGRASP_QUICK=1``, in the server's environment). It then runs notebook
06's trial panel on one quick trial by clicking its button. One screenshot per notebook goes to
``build/browser/``, and one of 02 after the slider move. Run it with ``make test-browser`` (``pytest --browser tests/browser``).
"""

from __future__ import annotations

import json
import os
import re
import shutil
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

from softgrasp.paths import repo_root

ROOT = repo_root()
NOTEBOOKS = sorted((ROOT / "notebooks").glob("0*.ipynb"))
SHOTS = ROOT / "build" / "browser"
CHROMIUM = os.environ.get("CHROMIUM", "/usr/bin/chromium")
INSTALL = "sudo apt-get install -y chromium"
BUDGET_S = 180
#: Flags for a machine without network: no first-run work, no background fetches, no QUIC retries.
CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
#: A code cell draws when it makes or shows a figure.
DRAWS = re.compile(
    r"\b(plt\.(subplots|figure|show)|save_figure|plot_\w+|frame_overview|fig5|\w+_figure|Image)\("
)
#: Cells whose output holds ipywidgets controls.
WIDGET_NOTEBOOKS = {"02_pregrasp_localization", "06_noise_experiment"}
SETTINGS = {
    "@jupyterlab/docmanager-extension/plugin.jupyterlab-settings": {"autosave": False},
    # Every cell in the page, so that every output can be checked.
    "@jupyterlab/notebook-extension/tracker.jupyterlab-settings": {"windowingMode": "none"},
    "@jupyterlab/apputils-extension/notification.jupyterlab-settings": {
        "checkForUpdates": False,
        "fetchNews": "false",
    },
}


def drawing_cells(path: Path) -> list[int]:
    cells = json.loads(path.read_text())["cells"]
    return [
        i
        for i, c in enumerate(cells)
        if c["cell_type"] == "code" and DRAWS.search("".join(c["source"]))
    ]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def lab(tmp_path_factory):
    """A JupyterLab server on copies of the notebooks: (base URL, token)."""
    if not (Path(CHROMIUM).is_file() and os.access(CHROMIUM, os.X_OK)):
        msg = f"no Chromium at {CHROMIUM}; install it with: {INSTALL}"
        print(msg)
        pytest.skip(msg)
    pytest.importorskip("playwright.sync_api")
    tmp = tmp_path_factory.mktemp("lab")
    (tmp / "notebooks").mkdir()
    for nb in NOTEBOOKS:
        shutil.copy(nb, tmp / "notebooks" / nb.name)
    (tmp / "figures").symlink_to(ROOT / "figures")
    settings = tmp / "settings"
    for name, value in SETTINGS.items():
        (settings / name).parent.mkdir(parents=True, exist_ok=True)
        (settings / name).write_text(json.dumps(value))
    port, token = _free_port(), "softgrasp-browser-test"
    env = dict(
        os.environ,
        SOFTGRASP_QUICK="1",
        JUPYTER_CONFIG_DIR=str(tmp / "config"),
        JUPYTER_RUNTIME_DIR=str(tmp / "runtime"),
        JUPYTER_DATA_DIR=str(tmp / "data"),
    )
    # Trusted, as `make lab` makes them: JupyterLab renders widgets only in trusted notebooks.
    jupyter = str(Path(sys.executable).with_name("jupyter"))
    subprocess.run(
        [jupyter, "trust", *sorted(str(p) for p in (tmp / "notebooks").glob("*.ipynb"))],
        env=env,
        check=True,
        capture_output=True,
    )
    cmd = [
        str(Path(sys.executable).with_name("jupyter")),
        "lab",
        "--no-browser",
        "--ServerApp.ip=127.0.0.1",
        f"--ServerApp.port={port}",
        "--ServerApp.port_retries=0",
        f"--IdentityProvider.token={token}",
        f"--ServerApp.root_dir={tmp}",
        f"--LabApp.user_settings_dir={settings}",
        f"--LabApp.workspaces_dir={tmp / 'workspaces'}",
        "--LabApp.news_url=",
    ]
    if os.geteuid() == 0:
        cmd.append("--allow-root")
    log = open(tmp / "lab.log", "w")
    server = subprocess.Popen(cmd, env=env, stdout=log, stderr=subprocess.STDOUT)
    base = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 60
        while True:
            try:
                with urllib.request.urlopen(f"{base}/api/status?token={token}", timeout=2):
                    break
            except OSError:
                if time.monotonic() > deadline or server.poll() is not None:
                    raise RuntimeError(  # noqa: B904
                        "JupyterLab did not start:\n" + (tmp / "lab.log").read_text()
                    )
                time.sleep(0.5)
        yield base, token, tmp
    finally:
        server.terminate()
        try:
            server.wait(timeout=20)
        except subprocess.TimeoutExpired:
            server.kill()
        log.close()


@pytest.fixture(scope="module")
def browser(lab, tmp_path_factory):
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        context = p.chromium.launch_persistent_context(
            str(tmp_path_factory.mktemp("chromium-profile")),
            executable_path=CHROMIUM,
            headless=True,
            args=CHROMIUM_ARGS,
            viewport={"width": 1280, "height": 1400},
        )
        try:
            yield context
        finally:
            context.close()


def _open(context, lab, nb: Path):
    """Open one notebook in its own workspace; (page, its notebook panel, 404s seen)."""
    base, token, _ = lab
    page = context.new_page()
    missing = []
    page.on("response", lambda r: missing.append(r.url) if r.status == 404 else None)
    page.on(
        "console",
        lambda m: missing.append(m.text) if m.type == "error" and "404" in m.text else None,
    )
    page.goto(f"{base}/lab/workspaces/{nb.stem}/tree/notebooks/{nb.name}?reset&token={token}")
    panel = page.locator(".jp-NotebookPanel").filter(has=page.locator(".jp-Notebook")).first
    n_cells = len(json.loads(nb.read_text())["cells"])
    panel.locator(".jp-Cell").nth(n_cells - 1).wait_for(timeout=60_000)
    page.locator(".jp-Notebook-ExecutionIndicator[data-status='idle']").first.wait_for(
        timeout=60_000
    )
    return page, panel, missing


def _check_notebook(context, lab, nb: Path) -> list[str]:
    page, panel, missing = _open(context, lab, nb)
    problems = []
    cells = panel.locator(".jp-Notebook > .jp-Cell, .jp-WindowedPanel-viewport > .jp-Cell")
    errors = panel.locator(".jp-OutputArea-output[data-mime-type='application/vnd.jupyter.stderr']")
    if errors.count():
        problems.append(f"{nb.stem}: error or warning output: {errors.first.inner_text()[:300]!r}")
    if nb.stem in WIDGET_NOTEBOOKS:
        widgets = panel.locator(".jp-OutputArea-output .jupyter-widgets")
        try:
            widgets.first.wait_for(timeout=30_000)
        except Exception:
            problems.append(f"{nb.stem}: its controls do not render as widgets")
        text = panel.locator(".jp-OutputArea-output").all_inner_texts()
        if any(re.search(r"\b(VBox|interactive)\(children=", t) for t in text):
            problems.append(f"{nb.stem}: a widget shows as text")
    page.wait_for_timeout(1500)  # images of the saved widget outputs, the figure link
    for i in drawing_cells(nb):
        if cells.nth(i).locator(".jp-OutputArea img").count() == 0:
            problems.append(f"{nb.stem}: cell {i} draws but shows no image")
    if page.locator(".lm-TabBar-tab.jp-mod-current.jp-mod-dirty").count():
        problems.append(f"{nb.stem}: marked modified on opening")
    if missing:
        problems.append(f"{nb.stem}: 404 in the browser: {sorted(set(missing))}")
    SHOTS.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(SHOTS / f"{nb.stem}.png"))
    if nb.stem == "02_pregrasp_localization":
        problems += _run_all_then_slide(page, cells, nb)
    elif nb.stem == "06_noise_experiment":
        problems += _run_trial_panel(page, cells, nb)
    page.close()
    return problems


#: Text in a widget's output that means the callback failed.
BROKEN = re.compile(r"Not connected to physics server|Traceback|\w+Error\b")


def _run_all_then_slide(page, cells, nb: Path) -> list[str]:
    """Run All Cells, wait for the kernel, move a slider: the control's output redraws, error-free."""
    name = nb.stem
    page.locator(".lm-MenuBar-item", has_text=re.compile(r"^Run$")).click()
    page.locator(".lm-Menu-item:has(.lm-Menu-itemLabel:text-is('Run All Cells'))").click()
    # The first cell imports the package for seconds: the queued prompts are seen.
    page.locator(".jp-InputPrompt", has_text="[*]").first.wait_for(timeout=30_000)
    page.wait_for_function(
        "() => ![...document.querySelectorAll('.jp-InputPrompt')]"
        ".some(e => e.textContent.includes('*'))",
        timeout=120_000,
    )
    page.locator(".jp-Notebook-ExecutionIndicator[data-status='idle']").first.wait_for()
    problems = []
    errors = page.locator(".jp-OutputArea-output[data-mime-type='application/vnd.jupyter.stderr']")
    if errors.count():
        return [f"{name}: error after Run All: {errors.first.inner_text()[:300]!r}"]
    source = ["".join(c["source"]) for c in json.loads(nb.read_text())["cells"]]
    cell = cells.nth(next(i for i, s in enumerate(source) if "widgets.interact(" in s))
    out = cell.locator(".widget-output")
    image = out.locator("img").first
    image.wait_for(timeout=30_000)
    before = image.get_attribute("src")
    slider = cell.locator(".widget-slider").first
    readout = slider.locator(".widget-readout").inner_text()
    handle = slider.locator(".noUi-handle").first
    handle.focus()
    page.keyboard.press("ArrowRight")
    deadline = time.monotonic() + 60
    redrawn = False
    while time.monotonic() < deadline:
        text = out.inner_text()
        if BROKEN.search(text):
            break
        if image.count() and image.get_attribute("src") not in (None, before):
            redrawn = True
            break
        page.wait_for_timeout(250)
    page.wait_for_timeout(500)
    moved = slider.locator(".widget-readout").inner_text()
    text = out.inner_text()
    if moved == readout:
        problems.append(f"{name}: the slider did not move (readout {readout!r})")
    if BROKEN.search(text):
        problems.append(f"{name}: moving a slider after Run All failed: {text[-300:]!r}")
    elif not redrawn:
        problems.append(f"{name}: moving a slider after Run All redrew no image")
    elif out.locator("img").count() == 0:
        problems.append(f"{name}: the control's output shows no image after the slider move")
    cell.scroll_into_view_if_needed()
    page.screenshot(path=str(SHOTS / f"{name}_after_run_all.png"))
    print(f"{name}: slider {readout} -> {moved} after Run All, output redrawn: {redrawn}")
    return problems


def _run_trial_panel(page, cells, nb: Path) -> list[str]:
    """Re-run the trial panel's cell in the live kernel, press "Run trial", wait for its outcome."""
    source = ["".join(c["source"]) for c in json.loads(nb.read_text())["cells"]]
    cell = cells.nth(next(i for i, s in enumerate(source) if s.rstrip().endswith("trial_panel()")))
    cell.locator(".jp-InputArea-editor").click()
    page.keyboard.press("Shift+Enter")
    button = cell.locator("button", has_text="Run trial")
    button.wait_for(timeout=90_000)
    page.wait_for_timeout(500)
    button.click()
    problems = []
    try:
        cell.get_by_text("outcome:").first.wait_for(timeout=90_000)
        cell.locator(".jp-OutputArea-output img").first.wait_for(timeout=30_000)
    except Exception:
        problems.append("06_noise_experiment: the trial panel showed no outcome and strip")
    cell.scroll_into_view_if_needed()
    page.screenshot(path=str(SHOTS / f"{nb.stem}_trial_panel.png"))
    return problems


def test_every_notebook_in_the_browser(lab, browser):
    start = time.monotonic()
    problems = []
    for nb in NOTEBOOKS:
        problems += _check_notebook(browser, lab, nb)
    took = time.monotonic() - start
    print(f"browser test: {len(NOTEBOOKS)} notebooks in {took:.0f} s; screenshots in {SHOTS}")
    assert not problems, "\n".join(problems)
    assert took < BUDGET_S, f"took {took:.0f} s, over the {BUDGET_S} s budget"
