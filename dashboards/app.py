"""`pcd dashboard STORE`: review a store's studies in the browser. A local web app on the standard
library's threaded HTTP server (no framework to keep patched; it serves a handful of JSON routes).

Security: binds 127.0.0.1 unless told otherwise; opens the store read-only (SQLite ``mode=ro``, so a
running sweep can keep writing); serves files only from its own static folder and the store's
artifact folder, after resolving the path (no ``..``, no symlink out); trial ids must be 16 hex
digits; every string from configs or the store reaches the page through ``textContent`` (the JS
never builds HTML from data), and JSON is served as ``application/json`` with ``nosniff``.

Routes: ``/`` (the app), ``/static/<file>``, ``/api/summary`` (live progress), ``/api/study/<name>``,
``/api/episodes``, ``/api/episode/<id>``, ``/api/pair/<id>`` (a trial beside its paired base),
``/api/reliance`` (object-reliance checks),
``/frame/<id>/<camera>/<kind>/<step>.png`` (kind: original,
masked, mask, overlay), ``/artifacts/<path>`` (raw artifact files, e.g. Parquet traces).
"""

from __future__ import annotations

import functools
import json
import re
import shutil
import threading
import urllib.parse
from collections.abc import Callable
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import numpy as np

from orchestrator.methods import method
from orchestrator.report.data import pooled_data, report_data, study_data
from orchestrator.report.figures import chart_series
from orchestrator.report.forest import forest, verdict
from orchestrator.report.reliance_tables import HEADERS, SETTING_HEADERS, reliance_data, setting_rows, table_rows
from orchestrator.report.tables import POOLED_HEADERS, pooled_table_rows
from orchestrator.store import ResultStore
from orchestrator.studies import setting, sweep_title
from workers.remote.hosts import allowed_hosts, host_allowed

STATIC = Path(__file__).resolve().parent / "static"
TRIAL_ID = re.compile(r"^[0-9a-f]{16}$")
FRAME_KINDS = ("original", "gt_mask", "mask", "masked", "overlay", "saliency", "saliency_masked")
CONTENT_TYPES = {".html": "text/html; charset=utf-8", ".js": "text/javascript; charset=utf-8",
                 ".css": "text/css; charset=utf-8", ".png": "image/png", ".svg": "image/svg+xml",
                 ".json": "application/json", ".md": "text/plain; charset=utf-8", ".csv": "text/csv; charset=utf-8",
                 ".parquet": "application/octet-stream", ".npz": "application/octet-stream"}


class NotFound(Exception):
    pass


def _finite(obj):
    if isinstance(obj, float):
        return obj if np.isfinite(obj) else None
    if isinstance(obj, dict):
        return {str(k): _finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(v) for v in obj]
    return obj


def to_json(obj) -> str:
    """Strict JSON (NaN and infinities become null: browsers reject them)."""
    return json.dumps(_finite(obj), default=str, allow_nan=False)


def inside(root: Path, relative: str) -> Path:
    """``root/relative`` if it resolves to a regular file inside ``root``; NotFound otherwise."""
    root = root.resolve()
    path = (root / relative).resolve()
    if not path.is_relative_to(root) or not path.is_file():
        raise NotFound(relative)
    return path


class Dashboard:
    """The data behind the pages, read from the store (read-only) on every request: live."""

    def __init__(self, store_path: str | Path):
        self.store_path = Path(store_path).resolve()
        ResultStore(self.store_path, readonly=True).close()  # fail now, clearly, if it is not there
        self.artifacts = self.store_path.with_suffix(".artifacts")

    def _store(self):
        return ResultStore(self.store_path, readonly=True)

    def summary(self) -> dict:
        """Progress only (polled every 2 s): counts per sweep, no aggregation."""
        store = self._store()
        try:
            counts, outside = dict(store.counts(current=True)), dict(store.outside())
            sweeps = store.sweeps()
            if sweeps:
                studies = []
                for sw in sweeps:
                    c = dict(store.counts(sw["name"]))
                    kind = sw["study"] or "main"
                    studies.append({"name": sw["name"], "study": kind, "title": sweep_title(sw),
                                    "counts": c, "total": sum(c.values())})
            else:  # a store from before sweeps were recorded
                keys = ("name", "study", "title", "counts", "total")
                studies = [{k: d[k] for k in keys} for d in report_data(self.store_path)]
        finally:
            store.close()
        return {"store": self.store_path.name, "counts": counts, "total": sum(counts.values()), "studies": studies,
                "outside": outside}

    def study(self, name: str) -> dict:
        store = self._store()
        try:
            sweeps = {sw["name"]: sw for sw in store.sweeps()}
            if name in sweeps:
                data = study_data(store, sweeps[name])
                return {**data, "chart": chart_series(data), "forest": forest(data["rows"]),
                        "verdict": verdict(data["rows"])}
        finally:
            store.close()
        for data in report_data(self.store_path):  # older stores
            if data["name"] == name:
                return {**data, "chart": chart_series(data), "forest": forest(data["rows"]),
                        "verdict": verdict(data["rows"])}
        raise NotFound(name)

    def verdicts(self) -> dict[str, str]:
        """Each study's one-line answer (orchestrator.report.forest.verdict), for the landing page: fetched once
        a page load, not polled, and computed again only when the store file has changed."""
        stat = self.store_path.stat()
        key = (stat.st_mtime_ns, stat.st_size)
        if getattr(self, "_verdicts", (None, None))[0] != key:
            self._verdicts = (key, {d["name"]: verdict(d["rows"]) for d in report_data(self.store_path)})
        return self._verdicts[1]

    def pooled(self) -> dict:
        """Every paired PCD cell pooled by alpha (the report's pooled_by_alpha table)."""
        rows = pooled_data(self.store_path)
        return {"headers": POOLED_HEADERS, "rows": pooled_table_rows(rows), "data": rows}

    def reliance(self) -> dict:
        """The stored object-reliance checks (`pcd reliance`), as the report tables them."""
        checks = reliance_data(self.store_path)
        row_flags = [bool(r["flag"]) for r in checks for _ in r["fits"]]  # every row of a flagged policy
        return {"headers": HEADERS, "rows": table_rows(checks), "row_flags": row_flags,
                "setting_headers": SETTING_HEADERS, "settings": setting_rows(checks),
                "flagged": sorted({f"{r['task']}/{r['shift']}/{r['policy']}" for r in checks if r["flag"]})}

    def episodes(self) -> list[dict]:
        """Finished episodes sorted by cell (task, scene, policy, method, setting), then seed; ``cell`` names
        the cell for the page's filter."""
        store = self._store()
        try:
            out = []
            for spec, res in store.results(current=True):
                cell = " / ".join([spec.task, spec.shift, spec.policy_label, spec.method, setting(spec)])
                out.append({"trial_id": spec.trial_id, "task": spec.task, "shift": spec.shift,
                            "policy": spec.policy_label, "method": spec.method,
                            "baseline": method(spec.method).baseline, "alpha": spec.alpha,
                            "annotator": spec.annotator, "setting": setting(spec), "cell": cell, "seed": spec.seed,
                            "success_any": res["success_any"], "success_final": res["success_final"],
                            "steps": res["steps"], "frames": (self.artifacts / f"{spec.trial_id}.npz").is_file()})
            return sorted(out, key=lambda e: (e["task"], e["shift"], e["policy"], not method(e["method"]).baseline,
                                              e["setting"], e["seed"]))
        finally:
            store.close()

    def episode(self, trial_id: str) -> dict:
        if not TRIAL_ID.match(trial_id):
            raise NotFound(trial_id)
        store = self._store()
        try:
            row = store.trial(trial_id)
        finally:
            store.close()
        if row is None:
            raise NotFound(trial_id)
        cameras, saliency = {}, None
        if (self.artifacts / f"{trial_id}.npz").is_file():
            frames = self._frames(trial_id)
            for key, arr in frames.items():
                if "/" not in key:
                    continue  # proprio, action, instruction
                cam, kind = key.split("/", 1)
                cameras.setdefault(cam, {"kinds": [], "steps": int(arr.shape[0])})["kinds"].append(kind)
            sal = self._saliency(trial_id)
            for cam, info in cameras.items():
                if "mask" in info["kinds"]:
                    info["kinds"].append("overlay")
                info["kinds"] += [("saliency" if k.endswith("/original") else "saliency_masked") for k in sal
                                  if k.startswith(cam + "/")]
            side = self.artifacts / f"{trial_id}.saliency.json"
            if side.is_file():
                saliency = json.loads(side.read_text())
        spec, result, status = row
        return {"trial_id": trial_id, "status": status, "spec": json.loads(spec.to_json()), "result": result,
                "baseline": method(spec.method).baseline, "cameras": cameras, "saliency": saliency}

    def pair(self, trial_id: str) -> dict:
        """One trial beside the base episode it is paired with (same task, scene, weights and seed): both
        episodes' pages and, where frames were saved, each step's executed action, for the side-by-side view."""
        ep = self.episode(trial_id)  # NotFound for an unknown id
        if ep["baseline"]:
            raise NotFound(f"{trial_id} is a base trial: open a PCD or CFG trial to see it beside its base")
        store = self._store()
        try:
            spec = store.trial(trial_id)[0]
            base = next((s.trial_id for s, _ in store.results(current=True)
                         if s.pairing == spec.pairing and method(s.method).baseline), None)
        finally:
            store.close()
        both = {"trial": ep, "base": None if base is None else self.episode(base)}
        for side in filter(None, both.values()):
            saved = (self.artifacts / f"{side['trial_id']}.npz").is_file()
            actions = self._frames(side["trial_id"]).get("action") if saved else None
            side["actions"] = None if actions is None else actions.tolist()
        return both

    @functools.lru_cache(maxsize=8)  # noqa: B019 - one app per process; frames of the last few episodes
    def _frames(self, trial_id: str) -> dict:
        path = inside(self.artifacts, f"{trial_id}.npz")
        with np.load(path, allow_pickle=False) as data:
            return {k: data[k] for k in data.files}

    @functools.lru_cache(maxsize=8)  # noqa: B019 - as _frames
    def _saliency(self, trial_id: str) -> dict:
        path = self.artifacts / f"{trial_id}.saliency.npz"
        if not path.is_file():
            return {}
        with np.load(inside(self.artifacts, path.name), allow_pickle=False) as data:
            return {k: data[k].astype(np.float32) for k in data.files}

    def frame_png(self, trial_id: str, camera: str, kind: str, step: int) -> bytes:
        import cv2  # lazy: OpenCV is only needed to encode an episode's frames

        if not TRIAL_ID.match(trial_id) or kind not in FRAME_KINDS:
            raise NotFound(trial_id)
        frames = self._frames(trial_id)
        if kind.startswith("saliency"):
            base = "masked" if kind == "saliency_masked" else "original"
            sal = self._saliency(trial_id).get(f"{camera}/{base}")
            if sal is None or not 0 <= step < len(sal):
                raise NotFound(kind)
            heat = sal[step] / max(float(sal[step].max()), 1e-12)
            color = cv2.applyColorMap((255 * heat).astype(np.uint8), cv2.COLORMAP_JET)[..., ::-1]
            img = (0.5 * frames[f"{camera}/{base}"][step] + 0.5 * color).astype(np.uint8)
            ok, buf = cv2.imencode(".png", cv2.cvtColor(img, cv2.COLOR_RGB2BGR))
            return buf.tobytes()
        source = "original" if kind == "overlay" else kind
        key = f"{camera}/{source}"
        if key not in frames or not 0 <= step < len(frames[key]):
            raise NotFound(key)
        img = frames[key][step]
        if kind in ("mask", "gt_mask"):
            img = np.repeat((img.astype(np.uint8) * 255)[..., None], 3, axis=2)
        elif kind == "overlay":
            mask = frames[f"{camera}/mask"][step].astype(bool)
            img = img.copy()
            img[mask] = (0.45 * img[mask] + 0.55 * np.array([255, 0, 80])).astype(np.uint8)
        ok, buf = cv2.imencode(".png", cv2.cvtColor(np.ascontiguousarray(img), cv2.COLOR_RGB2BGR))
        if not ok:
            raise NotFound(key)
        return buf.tobytes()


class Handler(BaseHTTPRequestHandler):
    app: Dashboard  # set on the subclass that make_server builds
    server_version = "pcd-dashboard"

    def log_message(self, fmt, *args):  # quiet; the CLI prints where it listens
        pass

    def _send(self, status: int, body: bytes, content_type: str) -> None:
        self.send_response(status)
        self.send_header("Content-Type", content_type)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("X-Content-Type-Options", "nosniff")
        self.send_header("Content-Security-Policy", "default-src 'self'; img-src 'self' data:; style-src 'self'")
        self.send_header("Cache-Control", "no-store")
        self.end_headers()
        self.wfile.write(body)

    def _json(self, obj) -> None:
        self._send(200, to_json(obj).encode(), "application/json")

    def _host_allowed(self) -> bool:
        """DNS rebinding: a page on another site that resolves its own name to this address sends its Host.
        Only the names this server was bound to are served (a server bound to every interface, on the
        user's word, takes any)."""
        return host_allowed(self.headers.get("Host"), getattr(self.server, "allowed_hosts", None))

    def do_GET(self) -> None:  # noqa: N802 - the stdlib's name
        if not self._host_allowed():
            return self._send(int(HTTPStatus.FORBIDDEN), b'{"error": "unknown Host"}', "application/json")
        raw = urllib.parse.urlsplit(self.path).path
        parts = [urllib.parse.unquote(p) for p in raw.split("/")[1:]]
        try:
            if raw == "/favicon.ico":
                return self._send(204, b"", "image/x-icon")
            if raw in ("/", "/index.html"):
                return self._send(200, (STATIC / "index.html").read_bytes(), CONTENT_TYPES[".html"])
            if any(p in ("..", ".") or "/" in p or "\\" in p or "\0" in p for p in parts):
                raise NotFound(raw)
            head, rest = parts[0], parts[1:]
            if head == "static" and len(rest) >= 1:
                path = inside(STATIC, "/".join(rest))
                return self._send(200, path.read_bytes(), CONTENT_TYPES.get(path.suffix, "application/octet-stream"))
            if head == "api" and rest == ["summary"]:
                return self._json(self.app.summary())
            if head == "api" and len(rest) == 2 and rest[0] == "study":
                return self._json(self.app.study(rest[1]))
            if head == "api" and rest == ["verdicts"]:
                return self._json(self.app.verdicts())
            if head == "api" and rest == ["pooled"]:
                return self._json(self.app.pooled())
            if head == "api" and rest == ["reliance"]:
                return self._json(self.app.reliance())
            if head == "api" and rest == ["episodes"]:
                return self._json(self.app.episodes())
            if head == "api" and len(rest) == 2 and rest[0] == "episode":
                return self._json(self.app.episode(rest[1]))
            if head == "api" and len(rest) == 2 and rest[0] == "pair":
                return self._json(self.app.pair(rest[1]))
            if head == "frame" and len(rest) == 4 and rest[3].endswith(".png") and rest[3][:-4].isdigit():
                png = self.app.frame_png(rest[0], rest[1], rest[2], int(rest[3][:-4]))
                return self._send(200, png, "image/png")
            if head == "artifacts" and rest:
                path = inside(self.app.artifacts, "/".join(rest))
                return self._send(200, path.read_bytes(), CONTENT_TYPES.get(path.suffix, "application/octet-stream"))
            raise NotFound(raw)
        except NotFound:
            self._send(404, b'{"error": "not found"}', "application/json")
        except Exception as err:  # noqa: BLE001 - a broken request must not take the server down
            self._send(500, json.dumps({"error": type(err).__name__}).encode(), "application/json")

    def do_POST(self) -> None:  # noqa: N802 - read-only app
        self._send(int(HTTPStatus.METHOD_NOT_ALLOWED), b'{"error": "read-only"}', "application/json")


def make_server(store_path: str | Path, host: str = "127.0.0.1", port: int = 0) -> ThreadingHTTPServer:
    handler = type("BoundHandler", (Handler,), {"app": Dashboard(store_path)})
    server = ThreadingHTTPServer((host, port), handler)
    server.daemon_threads = True
    server.allowed_hosts = allowed_hosts(host)
    return server


def serve(store_path: str | Path, host: str = "127.0.0.1", port: int = 8365) -> int:
    server = make_server(store_path, host, port)
    print(f"dashboard for {store_path} on http://{host}:{server.server_address[1]}/ (read-only; Ctrl-C stops)",
          flush=True)
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        return 130
    finally:
        server.server_close()
    return 0


def serve_in_thread(store_path: str | Path) -> tuple[str, Callable[[], None]]:
    """(base URL, stop) of a dashboard on a free loopback port (tests, screenshots)."""
    server = make_server(store_path)
    thread = threading.Thread(target=server.serve_forever, daemon=True, name="dashboard")
    thread.start()

    def stop():
        server.shutdown()
        server.server_close()

    return f"http://127.0.0.1:{server.server_address[1]}", stop


def export_static(store_path: str | Path, out_dir: str | Path) -> Path:
    """A copy of the dashboard that needs no server (to share): the same page and scripts, with every
    study's data embedded. The episode viewer needs the live app (frames are not copied)."""

    app = Dashboard(store_path)
    out = Path(out_dir)
    (out / "static").mkdir(parents=True, exist_ok=True)
    for f in STATIC.rglob("*"):
        if f.is_file():
            dest = out / "static" / f.relative_to(STATIC)
            dest.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(f, dest)
    summary = app.summary()
    data = {"summary": summary, "studies": {s["name"]: app.study(s["name"]) for s in summary["studies"]},
            "episodes": app.episodes(), "reliance": app.reliance(), "pooled": app.pooled(), "verdicts": app.verdicts()}
    # JSON in a data file the page loads with a <script> tag (no inline script: the CSP stays strict).
    text = to_json(data).replace("</", "<\\/")
    (out / "static" / "static-data.js").write_text(f"window.PCD_STATIC = {text};\n")
    page = (STATIC / "index.html").read_text().replace("/static/", "static/")
    page = page.replace('<script src="static/pair.js"></script>',
                        '<script src="static/static-data.js"></script>\n<script src="static/pair.js"></script>')
    (out / "index.html").write_text(page)
    return out
