"""The tablet page end to end: headless Chromium (Debian's) runs a real session through the text box."""

from __future__ import annotations

import os
import shutil
import socket
import threading
import time
from pathlib import Path

import pytest
from server_world import tour

from dialogue.server import Hub, create_app

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
if CHROMIUM is None and "CI" not in os.environ:
    pytest.skip("Debian's chromium is not installed (.ci/run installs it)", allow_module_level=True)
playwright = pytest.importorskip("playwright.sync_api") if "CI" not in os.environ else \
    __import__("playwright.sync_api", fromlist=["sync_playwright"])

SHOT = Path(__file__).resolve().parent.parent / "docs" / "tablet.png"


@pytest.fixture
def server(tmp_path):
    import uvicorn

    hub = Hub(tour(tmp_path / "session"))
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    config = uvicorn.Config(create_app(hub, token="tablet-token"), host="127.0.0.1", port=port, log_level="error")
    srv = uvicorn.Server(config)
    thread = threading.Thread(target=srv.run, daemon=True)
    thread.start()
    for _ in range(100):
        if srv.started:
            break
        time.sleep(0.05)
    yield f"http://127.0.0.1:{port}", hub
    srv.should_exit = True
    thread.join(10)
    hub.close()


def test_the_page_runs_a_session_through_the_text_box(server):
    url, hub = server
    with playwright.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox", "--disable-gpu"])
        try:
            page = browser.new_page(viewport={"width": 1024, "height": 640})  # a landscape tablet
            page.goto(f"{url}/?token=tablet-token")
            page.wait_for_function("document.getElementById('connection').textContent === 'live'")
            assert "object 1 of 8" in page.inner_text("#status")
            page.wait_for_function("document.getElementById('view').naturalWidth > 0")  # the object's image loaded
            assert page.locator("#dialogue li.L").all_inner_texts() == ["Robot:what is this?"]
            page.fill("#text", "this is an apple")
            page.press("#text", "Enter")
            page.wait_for_function("document.querySelectorAll('#dialogue li.L').length >= 2")
            lines = page.locator("#dialogue li.T, #dialogue li.L").all_inner_texts()
            assert lines[1] == "You:this is an apple" and lines[2].startswith("Robot:")
            assert "cost so far 5" in page.inner_text("#status")
            page.click("#next")
            page.wait_for_function("document.getElementById('status').textContent.includes('object 2 of 8')")
            page.wait_for_function("document.querySelectorAll('#dialogue li.L').length >= 3")
            robot = page.locator("#dialogue li.L").all_inner_texts()[-1]
            # it speaks first about the new object: a guess, or (a lime looks like nothing it has seen) a question
            assert robot.startswith("Robot:") and len(robot) > len("Robot:")
            assert "knows 1 label" in page.inner_text("#status")  # the apple it learned
            page.fill("#text", "no, it's a lime")
            page.click("#send")
            page.wait_for_function("document.querySelectorAll('#dialogue li.T').length === 2")
            page.wait_for_function("document.getElementById('status').textContent.includes('knows 2 label')")
            assert page.inner_text("#error") == ""
            if os.environ.get("ROBOT_SCREENSHOT"):
                page.screenshot(path=str(SHOT))
            # a phone: one column, nothing wider than the screen
            phone = browser.new_page(viewport={"width": 390, "height": 800})
            phone.goto(f"{url}/?token=tablet-token")
            phone.wait_for_function("document.querySelectorAll('#dialogue li.T').length === 2")
            width = phone.evaluate("document.documentElement.scrollWidth")
            assert width <= 390
            box_view, box_talk = phone.locator("#object").bounding_box(), phone.locator("#talk").bounding_box()
            assert box_talk["y"] >= box_view["y"] + box_view["height"] - 1  # stacked
            # without the token the page's API refuses
            other = browser.new_page()
            response = other.goto(f"{url}/v1/state")
            assert response.status == 401
        finally:
            browser.close()
    lines = hub.session.log_since(0)
    assert [x["text"] for x in lines if x.get("speaker") == "T"] == ["this is an apple", "no, it's a lime"]
