"""The README's pictures of the page: a dataset matched through it in headless chromium,
the stand-in person (nsil.web.person) answering; one picture of the matching view at a
question partway, one of the graph view of the result.

    python scripts/page_screenshot.py bench-results/page-matching/kitchen/demos.zarr \\
        --after 40 --out docs/images
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
import threading
import time
from pathlib import Path


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dataset")
    ap.add_argument("--after", type=int, default=10, help="answers before the picture")
    ap.add_argument("--out", default="docs/images")
    args = ap.parse_args()

    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import WebDriverWait

    from nsil.datasets import Dataset
    from nsil.explore import finish, graph_from_dataset, save_snapshots
    from nsil.web.matching import (
        Journal,
        MatchingSession,
        PageMatcher,
        build_with_page,
    )
    from nsil.web.person import Person, detector_truth
    from nsil.web.server import start

    data = Dataset(args.dataset)
    truth = detector_truth(data)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        session = MatchingSession(Journal(root / "graph-matching.json"), total=2 * len(data))

        def build() -> None:
            ex = build_with_page(session, lambda: graph_from_dataset(data, PageMatcher(session)))
            save_snapshots(ex, root / "graph-snapshots", root)
            (root / "graph.json").write_text(finish(ex.graph).to_json())
            session.finish(f"wrote graph.json: {ex.graph.num_nodes} states")

        running = start(root, session=session)
        threading.Thread(target=build, daemon=True).start()
        opts = webdriver.ChromeOptions()
        opts.binary_location = shutil.which("chromium") or "chromium"
        for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--window-size=1300,900"):
            opts.add_argument(flag)
        driver = webdriver.Chrome(service=Service(shutil.which("chromedriver")), options=opts)
        try:
            person = Person(running.url, truth)
            person.answer_until(lambda s: s["answered"] >= args.after)
            driver.get(running.url)
            WebDriverWait(driver, 30).until(
                lambda d: d.find_element(By.ID, "match-question").is_displayed()
                and d.execute_script("return document.getElementById('match-snapshot')"
                                     ".naturalWidth > 0"))
            time.sleep(1.0)  # the candidates' pictures
            driver.save_screenshot(str(out / "page-matching.png"))
            person.answer_until()
            driver.find_element(By.ID, "tab-graph").click()
            WebDriverWait(driver, 30).until(
                lambda d: d.find_elements(By.CSS_SELECTOR, "#graph-svg .node"))
            driver.find_elements(By.CSS_SELECTOR, "#graph-svg .node")[0].click()
            time.sleep(1.5)
            driver.save_screenshot(str(out / "page-graph.png"))
        finally:
            driver.quit()
            session.stop()
            running.stop()
    print(f"wrote {out / 'page-matching.png'} and {out / 'page-graph.png'}")


if __name__ == "__main__":
    main()
