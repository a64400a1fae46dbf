"""The dashboard in headless Chromium (playwright driving the system's chromium), on a hand-built
store with known numbers: pages load without console errors, the table and the chart carry the
store's numbers, the episode viewer shows frames, screenshots are taken; and the security rules:
loopback by default, read-only, no file outside the artifact folder, strings escaped."""

import hashlib
import http.client
import json
import shutil
import urllib.request

import pytest

from dashboards.app import export_static, make_server, serve_in_thread
from tests.fixture_store import EVIL_POLICY, build

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser") or shutil.which("google-chrome")
pytestmark = pytest.mark.skipif(CHROMIUM is None, reason="scripts/setup_chromium.sh installs chromium")


@pytest.fixture(scope="module")
def fixture(tmp_path_factory):
    path = tmp_path_factory.mktemp("dash") / "toy.sqlite"
    info = build(path, evil=True, shift_study=True)
    before = hashlib.sha256(path.read_bytes()).hexdigest()
    url, stop = serve_in_thread(path)
    yield {"path": path, "url": url, **info}
    stop()
    assert hashlib.sha256(path.read_bytes()).hexdigest() == before, "the dashboard wrote to the store"


@pytest.fixture(scope="module")
def browser():
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        yield b
        b.close()


def open_page(browser, url: str, ready: str):
    page = browser.new_page(viewport={"width": 1400, "height": 900})
    errors = []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.goto(url)
    page.wait_for_selector(f"body[data-ready='{ready}']")
    return page, errors


def test_overview_shows_live_progress(fixture, browser, tmp_path):
    page, errors = open_page(browser, fixture["url"] + "/#/", "#/")
    text = page.inner_text("#studies")
    assert "toy_alpha" in text and "30 ok, 0 failed, 0 running, 1 pending of 31" in text
    assert "refreshes every 2 s" in page.inner_text("#refresh")  # a trial still pending: live
    page.screenshot(path=str(tmp_path / "overview.png"), full_page=True)
    assert errors == []


def test_study_table_and_chart_carry_the_numbers(fixture, browser, tmp_path):
    page, errors = open_page(browser, fixture["url"] + "/#/study/toy_alpha", "#/study/toy_alpha")
    table = page.inner_text("#study-table")
    for cell in ("60.0% [31.3, 83.2] (6/10)", "80.0% [49.0, 94.3] (8/10)", "+33%", "0.688", "(2-/4+)",
                 "paired diff any-step", "Holm p (any)"):
        assert cell in table, cell
    datasets = page.evaluate("window.PCD_CHART.data.datasets.map(d => ({label: d.label, data: d.data}))")
    labels = page.evaluate("window.PCD_CHART.data.labels")
    assert labels == [0.5, 1]
    rate = next(d for d in datasets if d["label"] == "pick_cube / train / toy_policy")  # a series: task, scene, policy
    assert rate["data"] == [pytest.approx(0.8), pytest.approx(0.8)]
    base = next(d for d in datasets if d["label"].startswith("base"))
    assert base["data"] == [pytest.approx(0.6)] * 2
    page.select_option("#filter-policy", "toy_policy")
    assert page.locator("#study-table tr").count() == 4  # header + base + two alphas
    page.screenshot(path=str(tmp_path / "study.png"), full_page=True)
    assert errors == []


def test_a_study_page_leads_with_its_forest_and_the_overview_gives_each_verdict(fixture, browser):
    page, errors = open_page(browser, fixture["url"] + "/#/study/toy_alpha", "#/study/toy_alpha")
    assert page.evaluate("[...document.querySelector('main').children].slice(0, 3).map(e => e.id || e.className)") \
        == ["study-title", "verdict", "forest-box"]
    assert page.evaluate("document.getElementById('forest').height") > 0
    data = json.load(urllib.request.urlopen(fixture["url"] + "/api/study/toy_alpha"))
    assert [(f["facet"], round(f["diff"]), f["lost"], f["won"]) for f in data["forest"]] == [
        ("α=0.5", 20, 0, 2), ("α=1", 20, 2, 4)]
    assert data["verdict"] == "0 of 2 arm cells better than the base, 0 worse (Holm p < 0.05)"
    page, errors2 = open_page(browser, fixture["url"] + "/#/", "#/")
    assert data["verdict"] in page.inner_text("#studies")
    assert errors == errors2 == []


def test_study_table_names_the_scene_once(fixture, browser):
    headers = "[...document.querySelectorAll('#study-table th')].map(h => h.textContent)"
    page, errors = open_page(browser, fixture["url"] + "/#/study/toy_alpha", "#/study/toy_alpha")
    alpha_heads = page.evaluate(headers)
    page, errors2 = open_page(browser, fixture["url"] + "/#/study/toy_shifts", "#/study/toy_shifts")
    shift_heads = page.evaluate(headers)
    assert "alpha" in alpha_heads and len(shift_heads) == len(alpha_heads) - 1  # the alpha study keeps its x column
    assert shift_heads.count("scene") == 1 and "50.0% [9.5, 90.5] (1/2)" in page.inner_text("#study-table")
    assert errors == errors2 == []


def test_pages_fit_a_1400_px_window_and_episodes_sort_and_filter(fixture, browser, tmp_path):
    """#30's layout: the wide study table scrolls in its box (the page does not), no header repeats, and the
    episode list is in cell, then seed order with cell and outcome filters. Screenshots at 1400x1000."""
    overflow = "document.documentElement.scrollWidth > window.innerWidth"
    for route in ("#/study/toy_alpha", "#/study/toy_evil", "#/episodes"):
        page = browser.new_page(viewport={"width": 1400, "height": 1000})
        errors = []
        page.on("pageerror", lambda e, errors=errors: errors.append(str(e)))
        page.goto(fixture["url"] + "/" + route)
        page.wait_for_selector(f"body[data-ready='{route}']")
        assert not page.evaluate(overflow), route
        heads = page.evaluate("[...document.querySelectorAll('th')].map(h => h.textContent)")
        assert len(heads) == len(set(heads)), heads
        page.screenshot(path=str(tmp_path / f"{route.strip('#/').replace('/', '_')}.png"), full_page=True)
        assert errors == []
    rows = page.evaluate("[...document.querySelectorAll('#episodes tr')].slice(1).map(r => "
                         "[...r.children].map(c => c.textContent))")
    keys = [(r[1], r[2], r[3], r[4] != "base", r[5], int(r[6])) for r in rows]
    assert len(rows) > 3 and keys == sorted(keys)
    cell = page.evaluate("document.querySelector('#filter-cell option:nth-child(2)').value")
    page.select_option("#filter-cell", cell)
    column = "[...document.querySelectorAll('#episodes tr')].slice(1).map(r => r.children[{}].textContent)"
    shown = page.evaluate(column.format(6))
    assert 0 < len(shown) < len(rows) and shown == sorted(shown, key=int)
    page.select_option("#filter-outcome", "fail")
    assert set(page.evaluate(column.format(7))) <= {"fail"}


def test_episode_viewer_shows_original_masked_and_overlay(fixture, browser, tmp_path):
    trial = fixture["frames_trial"]
    page, errors = open_page(browser, fixture["url"] + f"/#/episode/{trial}", f"#/episode/{trial}")
    loaded = "[...document.querySelectorAll('.frames img')].every(i => i.complete && i.naturalWidth > 0)"
    for _ in range(100):  # (wait_for_function would eval a string: the page's CSP forbids that)
        if page.evaluate(loaded):
            break
        page.wait_for_timeout(100)
    assert page.evaluate(loaded)
    kinds = page.evaluate("[...document.querySelectorAll('.frames img')].map(i => i.dataset.kind)")
    assert kinds == ["original", "mask", "masked", "overlay", "saliency"]
    assert "original frames 25.0%" in page.inner_text("#saliency-summary")
    page.fill("#step-base_camera", "3")
    page.dispatch_event("#step-base_camera", "input")
    assert page.get_attribute(".frames img[data-kind='overlay']", "src").endswith("/3.png")
    page.screenshot(path=str(tmp_path / "episode.png"), full_page=True)
    assert errors == []


def test_one_seeds_pcd_episode_beside_its_base_frames_masked_frame_and_actions(fixture, browser, tmp_path):
    """The side-by-side view: one slider drives the base's frame, PCD's frame, the masked frame and the mask
    overlay, and the per-step action table gives both episodes' actions and their difference."""
    trial, base = fixture["frames_trial"], fixture["base_trial"]
    pair = json.load(urllib.request.urlopen(fixture["url"] + f"/api/pair/{trial}"))
    assert pair["base"]["trial_id"] == base and pair["base"]["spec"]["seed"] == pair["trial"]["spec"]["seed"] == 3
    assert _get(fixture["url"], f"/api/pair/{base}", "127.0.0.1") == 404  # a base trial has no base to sit beside
    page, errors = open_page(browser, fixture["url"] + f"/#/episode/{trial}", f"#/episode/{trial}")
    page.click("#pair-link")
    page.wait_for_selector(f"body[data-ready='#/pair/{trial}']")
    imgs = page.evaluate("[...document.querySelectorAll('.frames img')].map(i => [i.dataset.trial, i.dataset.kind])")
    assert imgs == [[base, "original"], [trial, "original"], [trial, "masked"], [trial, "overlay"]]
    page.fill("#pair-slider", "2")
    page.dispatch_event("#pair-slider", "input")
    assert all(src.endswith("/2.png") for src in page.evaluate(
        "[...document.querySelectorAll('.frames img')].map(i => i.src)"))
    rows = page.evaluate("[...document.querySelectorAll('#pair-step tr')].map(r => r.innerText)")
    assert len(rows) == 8 and all(r.split("\t")[-1] == "0.5000" for r in rows[1:]), rows
    assert page.is_visible("#pair-actions")
    page.screenshot(path=str(tmp_path / "pair.png"), full_page=True)
    assert errors == []


def test_strings_from_the_store_are_escaped(fixture, browser):
    page, errors = open_page(browser, fixture["url"] + "/#/study/toy_evil", "#/study/toy_evil")
    assert EVIL_POLICY in page.inner_text("#study-table")
    assert page.evaluate("document.querySelectorAll('img[src=x]').length") == 0
    assert page.evaluate("window.PWNED === undefined")
    assert errors == []


def _get(url: str, path: str, host_header: str | None = None) -> int:
    host, port = url.removeprefix("http://").split(":")
    conn = http.client.HTTPConnection(host, int(port), timeout=10)
    conn.request("GET", path, headers={"Host": host_header} if host_header else {})  # sent as written
    status = conn.getresponse().status
    conn.close()
    return status


def test_pooled_page_shows_every_paired_cell_by_alpha(fixture, browser):
    page, errors = open_page(browser, fixture["url"] + "/#/pooled", "#/pooled")
    table = page.inner_text("#pooled")
    assert "+20.0 [" in table and "2 / 4" in table and errors == []


def test_a_foreign_host_header_is_refused(fixture):
    """DNS rebinding: another site's name pointed at 127.0.0.1 must not read the store."""
    port = fixture["url"].rsplit(":", 1)[1]
    for name in ("evil.example", f"evil.example:{port}", "127.0.0.2", "localhost.evil.example"):
        assert _get(fixture["url"], "/api/summary", name) == 403, name
    for name in (f"127.0.0.1:{port}", f"localhost:{port}", "localhost", f"[::1]:{port}"):
        assert _get(fixture["url"], "/api/summary", name) == 200, name


def test_a_study_kind_this_version_does_not_know_is_tabled_not_a_500(tmp_path):
    import json
    import urllib.request

    from orchestrator.store import ResultStore

    path = tmp_path / "future.sqlite"
    build(path)
    store = ResultStore(path)
    (sweep,) = store.sweeps()
    ids = [r[0] for r in store.db.execute("SELECT trial_id FROM sweep_trials WHERE sweep=?", (sweep["name"],))]
    store.record_sweep("from_the_future", "a_study_kind_of_2030", json.dumps(sweep["config"]), ids)
    store.close()
    url, stop = serve_in_thread(path)
    try:
        summary = json.loads(urllib.request.urlopen(url + "/api/summary", timeout=10).read())
        (future,) = [s for s in summary["studies"] if s["name"] == "from_the_future"]
        assert "does not know" in future["title"]
        study = json.loads(urllib.request.urlopen(url + "/api/study/from_the_future", timeout=10).read())
        assert len(study["rows"]) == 3
    finally:
        stop()


def test_trials_no_sweep_holds_any_more_are_counted_apart_not_as_unfinished(browser, tmp_path):
    """A config that dropped trials (a replaced checkpoint, an arm taken out) leaves them in the store: the
    overview's progress is over what the sweeps hold now, and the dropped ones get a line of their own."""
    import json

    from orchestrator.store import ResultStore

    path = tmp_path / "dropped.sqlite"
    build(path)
    store = ResultStore(path)
    for sw in store.sweeps():
        ids = [r[0] for r in store.db.execute("SELECT trial_id FROM sweep_trials WHERE sweep=? ORDER BY trial_id",
                                              (sw["name"],))]
        store.record_sweep(sw["name"], sw["study"], json.dumps(sw["config"]), ids[3:])
    held, outside = store.counts(current=True), store.outside()
    store.close()
    assert sum(outside.values()) > 0 and sum(held.values()) + sum(outside.values()) == 31
    url, stop = serve_in_thread(path)
    try:
        page, errors = open_page(browser, url + "/#/", "#/")
        progress, apart = page.inner_text("#total-progress"), page.inner_text("#outside")
        pending, total = held.get("pending", 0), sum(held.values())
        assert f"{held['ok']} ok, 0 failed, 0 running, {pending} pending of {total}" in progress
        assert f"and {sum(outside.values())} trials that no sweep's config holds any more" in apart
        assert errors == []
    finally:
        stop()


def test_a_finished_store_is_not_polled_and_a_long_title_fits_1400_px(browser, tmp_path):
    """#44.7: the overview kept polling a finished store every 2 s, and a study's long title pushed its table
    past a 1400 px window. (The fixture store, with a pending trial, is polled: test_overview_shows_live_progress.)"""
    import json

    from orchestrator.store import ResultStore

    path = tmp_path / "done.sqlite"
    build(path)
    store = ResultStore(path)
    pending = [r[0] for r in store.db.execute("SELECT trial_id FROM trials WHERE status='pending'")]
    for tid in pending:
        store.db.execute("DELETE FROM sweep_trials WHERE trial_id=?", (tid,))
        store.db.execute("DELETE FROM trials WHERE trial_id=?", (tid,))
    store.record_sweep("bridge_shift", "bridge_shift", json.dumps({"name": "bridge_shift"}), [])  # a long title
    store.close()
    url, stop = serve_in_thread(path)
    try:
        page, errors = open_page(browser, url + "/#/", "#/")
        assert "not refreshing" in page.inner_text("#refresh")
        requests = []
        page.on("request", lambda r: requests.append(r.url) if "/api/" in r.url else None)
        page.wait_for_timeout(2600)
        assert requests == []  # no poll after the first load
        assert not page.evaluate("document.documentElement.scrollWidth > window.innerWidth")
        assert errors == []
    finally:
        stop()


def test_no_file_outside_the_artifact_folder(fixture):
    url, trial = fixture["url"], fixture["frames_trial"]
    assert _get(url, f"/artifacts/{trial}.npz") == 200
    assert _get(url, "/static/app.js") == 200
    (fixture["path"].parent / "secret.txt").write_text("do not serve")
    for path in ("/artifacts/../secret.txt", "/artifacts/..%2Fsecret.txt", "/artifacts/%2e%2e/secret.txt",
                 "/static/../../orchestrator/cli.py", "/artifacts//etc/passwd", "/artifacts/%2Fetc%2Fpasswd",
                 "/static/..%5c..%5cpyproject.toml", f"/frame/{trial}/../base_camera/original/0.png",
                 "/api/episode/..%2F..%2Fsecret", "/frame/zzzz/base_camera/original/0.png"):
        assert _get(url, path) == 404, path


def test_loopback_by_default_and_read_only(fixture):
    server = make_server(fixture["path"])
    try:
        assert server.server_address[0] == "127.0.0.1"
    finally:
        server.server_close()
    host, port = fixture["url"].removeprefix("http://").split(":")
    conn = http.client.HTTPConnection(host, int(port), timeout=10)
    conn.request("POST", "/api/summary", body=b"{}")
    assert conn.getresponse().status == 405


def test_static_export_opens_without_a_server(fixture, browser, tmp_path):
    site = export_static(fixture["path"], tmp_path / "site")
    page, errors = open_page(browser, (site / "index.html").as_uri() + "#/study/toy_alpha", "#/study/toy_alpha")
    assert "80.0% [49.0, 94.3] (8/10)" in page.inner_text("#study-table")
    assert errors == []


def test_reliance_page_shows_the_report_rows_and_flags_the_object_blind_policy(fixture, browser, tmp_path):
    from orchestrator.report.reliance_tables import reliance_data, table_rows

    page, errors = open_page(browser, fixture["url"] + "/#/reliance", "#/reliance")
    text = page.inner_text("#reliance")
    for row in table_rows(reliance_data(fixture["path"])):  # the report's own strings, cell by cell
        for cell in row:
            assert cell in text
    assert page.locator("#reliance tr.flagged").count() == 3  # the flagged policy's three conditions
    assert "flagged: move_near/cue_broken/" in page.inner_text("#flagged")
    settings = page.inner_text("#reliance-settings")  # per setting and family: 2 checked, 1 uses the object
    assert "carry@27\tdiffusion\t2\t1\tmove_near/cue_broken/follows_both" in settings, settings
    assert page.evaluate("window.PWNED") is None  # its HTML name stayed text
    page.screenshot(path=str(tmp_path / "reliance.png"), full_page=True)
    assert errors == []
    site = export_static(fixture["path"], tmp_path / "site")
    page, errors = open_page(browser, (site / "index.html").as_uri() + "#/reliance", "#/reliance")
    assert "uses object and cue" in page.inner_text("#reliance") and errors == []
