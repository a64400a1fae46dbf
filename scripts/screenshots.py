"""Screenshots of the dashboard for the docs: `python scripts/screenshots.py STORE OUT_DIR [trial_id] [--widths W,W]`.
Starts the dashboard on a free loopback port, opens the overview, every study, the object-reliance
page (when the store has checks) and (optionally) one
episode, with a PCD trial also beside its base, in headless Chromium, and saves full-page PNGs."""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

from dashboards.app import Dashboard, serve_in_thread


def main() -> None:
    args = sys.argv[1:]
    widths = [1500]
    if "--widths" in args:  # window widths, each shot named <page>_<width>.png
        i = args.index("--widths")
        widths = [int(w) for w in args[i + 1].split(",")]
        del args[i:i + 2]
    store, out = args[0], Path(args[1])
    trial = args[2] if len(args) > 2 else None
    out.mkdir(parents=True, exist_ok=True)
    from playwright.sync_api import sync_playwright

    url, stop = serve_in_thread(store)
    pages = [("overview", "#/")] + [(f"study_{s['name']}", f"#/study/{s['name']}")
                                    for s in Dashboard(store).summary()["studies"]]
    if Dashboard(store).reliance()["rows"]:
        pages.append(("object_reliance", "#/reliance"))
    if trial:
        pages.append((f"episode_{trial}", f"#/episode/{trial}"))
        if not Dashboard(store).episode(trial)["baseline"]:  # and the seed beside its base episode
            pages.append((f"pair_{trial}", f"#/pair/{trial}"))
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=chromium, args=["--no-sandbox"])
            for (name, route), width in ((p, w) for p in pages for w in widths):
                page = browser.new_page(viewport={"width": width, "height": 900})
                page.goto(url + "/" + route)
                page.wait_for_selector(f"body[data-ready='{route}']")
                page.wait_for_timeout(500)
                shot = out / (f"{name}.png" if widths == [1500] else f"{name}_{width}.png")
                page.screenshot(path=str(shot), full_page=True)
                print(shot)
            browser.close()
    finally:
        stop()


if __name__ == "__main__":
    main()
