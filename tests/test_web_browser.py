"""The page in a real headless browser (Debian's chromium through Selenium; no browser is
downloaded): a person's matches answered by clicks and keys build the detector's graph of
the tiny shipped dataset, an undo included; the graph view then draws it with pictures.

Skipped where no chromium is installed, except under ``NSIL_REQUIRE_BROWSER=1`` (the
README's test command sets it, after installing chromium), where a missing browser fails.
"""

from __future__ import annotations

import json
import os
import shutil
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from nsil.datasets import Dataset
from nsil.explore import DetectorMatcher, graph_from_dataset, save_snapshots
from nsil.web.matching import Journal, MatchingSession, PageMatcher, build_with_page, picture_key
from nsil.web.person import transitions
from nsil.web.server import start
from test_web import TINY, truth

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
DRIVER = shutil.which("chromedriver")

if not (CHROMIUM and DRIVER):
    if os.environ.get("NSIL_REQUIRE_BROWSER") == "1":
        raise RuntimeError("NSIL_REQUIRE_BROWSER=1 but chromium or chromedriver is missing")
    pytest.skip("no chromium and chromedriver installed", allow_module_level=True)

webdriver = pytest.importorskip("selenium.webdriver")
from selenium.webdriver.chrome.service import Service  # noqa: E402
from selenium.webdriver.common.by import By  # noqa: E402
from selenium.webdriver.support.ui import WebDriverWait  # noqa: E402


@pytest.fixture
def browser() -> Iterator[Any]:
    opts = webdriver.ChromeOptions()
    opts.binary_location = str(CHROMIUM)
    for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                 "--window-size=1400,1000"):
        opts.add_argument(flag)
    driver = webdriver.Chrome(service=Service(executable_path=str(DRIVER)), options=opts)
    driver.set_page_load_timeout(30)
    try:
        yield driver
    finally:
        driver.quit()


def test_a_person_builds_the_graph_in_the_browser(tmp_path: Path, browser: Any) -> None:
    seen = truth()
    session = MatchingSession(Journal(tmp_path / "graph-matching.json"), total=6)
    got: dict[str, Any] = {}

    def build() -> None:
        try:
            ex = build_with_page(session, lambda: graph_from_dataset(Dataset(TINY),
                                                                     PageMatcher(session)))
            save_snapshots(ex, tmp_path / "graph-snapshots", tmp_path)
            from nsil.explore import finish

            (tmp_path / "graph.json").write_text(finish(ex.graph).to_json())
            got["graph"] = ex.graph
            session.finish("graph written")
        except BaseException as e:  # reported by the test
            got["error"] = e

    running = start(tmp_path, session=session)
    worker = threading.Thread(target=build, daemon=True)
    worker.start()
    wait = WebDriverWait(browser, 30)
    try:
        browser.get(running.url)
        answered, undone = 0, False
        deadline = time.monotonic() + 120
        while "error" not in got and time.monotonic() < deadline:
            if browser.find_element(By.ID, "match-done").is_displayed():
                break
            q = session.question
            if q is None or not browser.find_element(By.ID, "match-question").is_displayed():
                time.sleep(0.1)
                continue
            # The page shows this question once its snapshot has loaded.
            wait.until(lambda d, qid=q.id: d.execute_script(
                "const i = document.getElementById('match-snapshot');"
                "return i.complete && i.naturalWidth > 0"
                " && i.src.includes('question=' + arguments[0])",
                qid))
            want = seen[picture_key(q.snapshot.png)]
            same = [i for i, k in enumerate(q.known) if seen[picture_key(k.png)] == want]
            body = browser.find_element(By.TAG_NAME, "body")
            if same:
                buttons = browser.find_elements(By.CSS_SELECTOR, "#match-candidates button.pick")
                match = [b for b in buttons if b.get_attribute("data-state") == str(same[0])]
                assert match, "the state to pick is among the nearest shown"
                match[0].click()
            else:
                body.send_keys("n")
            answered += 1
            wait.until(lambda d, qid=q.id: session.question is None
                       or session.question.id != qid)
            if answered == 2 and not undone:
                wait.until(lambda d: d.find_element(By.ID, "match-undo").is_enabled())
                body.send_keys("u")
                undone = True
        assert "error" not in got, got.get("error")
        wait.until(lambda d: d.find_element(By.ID, "match-done").is_displayed())
        progress = browser.find_element(By.ID, "match-progress").text
        assert "of 6" in progress and "rebuilt 1x" in progress, progress
        worker.join(10)
        expected = graph_from_dataset(Dataset(TINY), DetectorMatcher()).graph
        assert transitions(got["graph"]) == transitions(expected)
        # The graph view draws the written graph, a picture per state.
        browser.find_element(By.ID, "tab-graph").click()
        wait.until(lambda d: len(d.find_elements(By.CSS_SELECTOR, "#graph-svg .node"))
                   == expected.num_nodes)
        pictures = browser.find_elements(By.CSS_SELECTOR, "#graph-svg image")
        assert len(pictures) == expected.num_nodes
        browser.find_elements(By.CSS_SELECTOR, "#graph-svg .node")[0].click()
        wait.until(lambda d: "State s0" in d.find_element(By.ID, "graph-node").text)
        # The chosen state's transitions are the ones drawn out.
        edges = json.loads((tmp_path / "graph.json").read_text())["edges"]
        near = browser.find_elements(By.CSS_SELECTOR, "#graph-svg .edge.near")
        assert len(near) == sum("s0" in (e["source"], e["target"]) for e in edges) > 0
        if os.environ.get("NSIL_SCREENSHOT"):
            browser.save_screenshot(os.environ["NSIL_SCREENSHOT"])
    finally:
        session.stop()
        running.stop()
