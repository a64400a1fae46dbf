"""Screenshots of the dashboard for the docs: `python scripts/screenshots.py STORE OUT_DIR [trial_id]`.
Starts the dashboard on a free loopback port, opens the overview, every study, the object-reliance
page (when the store has checks) and (optionally) one
episode in headless Chromium, and saves full-page PNGs."""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

from dashboards.app import Dashboard, serve_in_thread


def main() -> None:
    store, out = sys.argv[1], Path(sys.argv[2])
    trial = sys.argv[3] if len(sys.argv) > 3 else None
    out.mkdir(parents=True, exist_ok=True)
    from playwright.sync_api import sync_playwright

    url, stop = serve_in_thread(store)
    pages = [("overview", "#/")] + [(f"study_{s['name']}", f"#/study/{s['name']}")
                                    for s in Dashboard(store).summary()["studies"]]
    if Dashboard(store).reliance()["rows"]:
        pages.append(("object_reliance", "#/reliance"))
    if trial:
        pages.append((f"episode_{trial}", f"#/episode/{trial}"))
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=chromium, args=["--no-sandbox"])
            for name, route in pages:
                page = browser.new_page(viewport={"width": 1500, "height": 900})
                page.goto(url + "/" + route)
                page.wait_for_selector(f"body[data-ready='{route}']")
                page.wait_for_timeout(500)
                page.screenshot(path=str(out / f"{name}.png"), full_page=True)
                print(out / f"{name}.png")
            browser.close()
    finally:
        stop()


if __name__ == "__main__":
    main()
