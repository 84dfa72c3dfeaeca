"""The viewer end to end in a headless browser (issue 19, item 2: "a headless browser opens it, a
slider moves, the scene updates").

Debian's Chromium (``/usr/bin/chromium``) is driven by Selenium through Debian's chromedriver
(``/usr/bin/chromedriver``; no browser or driver is downloaded): the page of a running viewer is
opened, a joint slider is moved with the keyboard on the slider element, and the server's state
is checked against the library (the reference closure residual, the finger's own forward
kinematics, the panel's numbers recomputed) and the page against the server (the slider shows
the closed θ, the panel the new numbers).  The slow test also waits until WebGL (SwiftShader,
software) has drawn the scene — the object's colour in the screenshot outside the GUI panel —
and checks that a second screenshot after the move differs there.

Without a browser the tests are skipped, except under CI (``CI`` set), where they fail: .ci/run
installs Debian's chromium and chromium-driver.
"""

from __future__ import annotations

import io
import os
import shutil
import tempfile
import time
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np
import pytest

pytest.importorskip("viser")

from dexkin.app import build_scenario
from dexkin.io import load_scenario
from dexkin.viz.scene import OBJECT_RGB
from dexkin.viz.viewer import view
from dexkin.viz.viewer_numbers import view_numbers
from helpers import free_port, node_pose

CHROMIUM = "/usr/bin/chromium"
CHROMEDRIVER = "/usr/bin/chromedriver"
FLAGS = ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--disable-dev-shm-usage", "--window-size=800,600", "--use-angle=swiftshader",
         "--enable-unsafe-swiftshader")
#: Seconds to wait for the page, a server update, the first WebGL frame (SwiftShader on a
#: loaded machine: tens of seconds).
PAGE_TIMEOUT = 60.0
UPDATE_TIMEOUT = 30.0
DRAW_TIMEOUT = 120.0
#: Pose agreement of a scene node (float32 quaternions in viser).
POSE_TOL = 1e-6
#: Keyboard steps of the slider (each one slider step, range / SLIDER_STEPS).
KEY_STEPS = 5


def _missing() -> str | None:
    try:
        import selenium  # noqa: F401
    except ImportError:
        return "selenium is not installed (pip install 'dexkin[test]')"
    for path in (CHROMIUM, CHROMEDRIVER):
        if not (os.path.exists(path) or shutil.which(os.path.basename(path))):
            return f"{path} is missing (apt-get install chromium chromium-driver)"
    return None


def _require_browser() -> None:
    why = _missing()
    if why is None:
        return
    if os.environ.get("CI"):
        pytest.fail(f"the headless-browser test cannot run under CI: {why}")
    pytest.skip(why)


def _path(p: str) -> str:
    return p if os.path.exists(p) else str(shutil.which(os.path.basename(p)))


def _start_browser(*extra: str) -> tuple[Any, str]:
    _require_browser()
    from selenium import webdriver
    from selenium.webdriver.chrome.options import Options
    from selenium.webdriver.chrome.service import Service

    # Selenium Manager never fetches a browser or driver: both paths are given, and offline.
    os.environ.setdefault("SE_OFFLINE", "true")
    opts = Options()
    opts.binary_location = _path(CHROMIUM)
    profile = tempfile.mkdtemp(prefix="dexkin-chromium-")
    for flag in (*FLAGS, *extra, f"--user-data-dir={profile}"):
        opts.add_argument(flag)
    driver = webdriver.Chrome(service=Service(_path(CHROMEDRIVER)), options=opts)
    driver.set_page_load_timeout(PAGE_TIMEOUT)
    return driver, profile


@pytest.fixture
def browser() -> Iterator[Any]:
    """Chromium with WebGL on SwiftShader, 800 × 600."""
    driver, profile = _start_browser()
    try:
        yield driver
    finally:
        driver.quit()
        shutil.rmtree(profile, ignore_errors=True)


def wait_for(cond: Callable[[], Any], timeout: float, what: str) -> Any:
    deadline = time.monotonic() + timeout
    while True:
        got = cond()
        if got:
            return got
        if time.monotonic() > deadline:
            pytest.fail(f"timed out after {timeout:g} s waiting for {what}")
        time.sleep(0.1)


@pytest.fixture(scope="module")
def built():
    return build_scenario(load_scenario("examples/three_finger_sphere.yaml"))


def page_sliders(driver: Any) -> list[Any]:
    return driver.find_elements("css selector", "[role=slider]")


def panel_rect(driver: Any) -> dict[str, float]:
    """The GUI panel's rectangle: the smallest element holding the sliders and the numbers."""
    return driver.execute_script("""
        const s = document.querySelector('[role=slider]');
        let a = s;
        while (a && !a.innerText.includes('rank G')) a = a.parentElement;
        const r = a.getBoundingClientRect();
        return {x: r.x, y: r.y, w: r.width, h: r.height, dpr: window.devicePixelRatio};""")


def scene_pixels(driver: Any) -> tuple[np.ndarray, np.ndarray]:
    """The screenshot ``(h, w, 3)`` and the mask of the scene (outside the GUI panel)."""
    from PIL import Image

    img = np.asarray(Image.open(io.BytesIO(driver.get_screenshot_as_png())).convert("RGB"),
                     dtype=np.float64)
    r = panel_rect(driver)
    d = r["dpr"]
    mask = np.ones(img.shape[:2], dtype=bool)
    y0, y1 = int(d * r["y"]) - 4, int(d * (r["y"] + r["h"])) + 4
    x0, x1 = int(d * r["x"]) - 4, int(d * (r["x"] + r["w"])) + 4
    mask[max(y0, 0):max(y1, 0), max(x0, 0):max(x1, 0)] = False
    return img, mask


def object_fraction(img: np.ndarray, mask: np.ndarray) -> float:
    """Fraction of the scene's pixels of the object's hue (lit or shaded).

    A pixel's chroma (its colour minus its grey level) is compared with the object colour's:
    the same direction (cosine > 0.97) and 0.3-1.6 × its strength.
    """
    ref = 255 * np.asarray(OBJECT_RGB)
    ref_c = ref - ref.mean()
    c = img - img.mean(axis=-1, keepdims=True)
    n = np.linalg.norm(c, axis=-1)
    cos = (c @ ref_c) / np.maximum(n * np.linalg.norm(ref_c), 1e-9)
    ratio = n / np.linalg.norm(ref_c)
    hit = (cos > 0.97) & (ratio > 0.3) & (ratio < 1.6) & mask
    return float(hit.sum() / max(mask.sum(), 1))


def move_slider_with_keys(driver: Any, index: int, steps: int) -> None:
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.keys import Keys

    el = page_sliders(driver)[index]
    driver.execute_script("arguments[0].focus();", el)
    ActionChains(driver).send_keys(*([Keys.ARROW_RIGHT] * steps)).perform()


def settle(viewer: Any, moved: Callable[[], bool]) -> None:
    """Wait until the server has closed the moved θ and stopped changing (0.5 s quiet)."""
    wait_for(moved, UPDATE_TIMEOUT, "the server to close the slider's θ")
    last = viewer.state.joint_angles()
    quiet = time.monotonic()
    deadline = quiet + UPDATE_TIMEOUT
    while time.monotonic() - quiet < 0.5 and time.monotonic() < deadline:
        time.sleep(0.1)
        now = viewer.state.joint_angles()
        if not np.array_equal(now, last):
            last, quiet = now, time.monotonic()


def check_server_state(viewer: Any, built: Any, th0: np.ndarray) -> None:
    """The state reached is closed and drawn as the library computes it."""
    g = built.grasp
    st = viewer.state
    assert float(np.max(g.closure_residual(st))) <= built.scenario.tolerances.closure
    assert st.joint_angles()[1] > th0[1] + 1e-3  # the key presses moved θ1 up
    for k, c in enumerate(g.contacts):
        i = [f.name for f in g.fingers].index(c.finger)
        fk = g.fingers[i].forward_kinematics(st.finger_configs[i], c.link)
        assert np.allclose(node_pose(viewer, f"/tip{k}"), fk, atol=POSE_TOL)
    want = view_numbers(g, st, built.scenario.tolerances.rank)
    assert viewer.numbers == want
    assert viewer.panel.content == want.as_markdown()


def page_shows(driver: Any, viewer: Any) -> bool:
    """The page's slider θ1 and panel show the server's closed state."""
    num = viewer.numbers
    text = driver.execute_script("return document.body.innerText")
    now = float(page_sliders(driver)[1].get_attribute("aria-valuenow"))
    return (f"closure residual: {num.closure_residual:.3g}" in text
            and f"margin: {num.margin:.4g}" in text
            and abs(now - viewer.sliders[1].value) < 1e-9)


def test_a_slider_moved_in_the_browser_re_solves_closure(browser, built) -> None:
    """Page + keyboard + server update, no pixels (the quick one).

    Without the environment map: SwiftShader's prefiltering of it blocks the page for tens of
    seconds before the first frame (the slow test keeps it).
    """
    with view(built, port=free_port()) as v:
        v.server.scene.configure_environment_map(hdri=None)
        browser.get(f"http://127.0.0.1:{v.server.get_port()}/")
        wait_for(lambda: len(page_sliders(browser)) >= built.grasp.n, PAGE_TIMEOUT,
                 "the joint sliders in the page")
        th0 = v.state.joint_angles().copy()
        move_slider_with_keys(browser, 1, KEY_STEPS)
        settle(v, lambda: v.state.joint_angles()[1] > th0[1] + 1e-3)
        check_server_state(v, built, th0)
        wait_for(lambda: page_shows(browser, v), UPDATE_TIMEOUT,
                 "the page to show the closed θ and the new numbers")


@pytest.mark.slow
def test_the_browser_draws_the_scene_and_redraws_it_after_a_slider_move(browser, built) -> None:
    """WebGL draws the object; a keyboard slider move changes the picture (SwiftShader: slow)."""
    with view(built, port=free_port()) as v:
        browser.get(f"http://127.0.0.1:{v.server.get_port()}/")
        wait_for(lambda: len(page_sliders(browser)) >= built.grasp.n, PAGE_TIMEOUT,
                 "the joint sliders in the page")

        def drawn() -> tuple[np.ndarray, np.ndarray] | None:
            img, mask = scene_pixels(browser)
            return (img, mask) if object_fraction(img, mask) > 0.005 else None

        img0, mask = wait_for(drawn, DRAW_TIMEOUT, "WebGL to draw the object")
        assert np.ptp(img0[mask], axis=0).max() > 50  # not blank
        th0 = v.state.joint_angles().copy()
        move_slider_with_keys(browser, 1, KEY_STEPS)
        settle(v, lambda: v.state.joint_angles()[1] > th0[1] + 1e-3)
        check_server_state(v, built, th0)
        wait_for(lambda: page_shows(browser, v), UPDATE_TIMEOUT,
                 "the page to show the closed θ and the new numbers")

        def changed() -> bool:
            img1, mask1 = scene_pixels(browser)
            m = mask & mask1
            return bool((np.abs(img1 - img0).sum(axis=-1)[m] > 30).sum() > 200)

        wait_for(changed, DRAW_TIMEOUT, "the picture to change after the move")
        img1, mask1 = scene_pixels(browser)
        assert object_fraction(img1, mask1) > 0.005  # the object is still drawn
