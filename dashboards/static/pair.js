// One seed's PCD (or CFG) episode beside the base episode it is paired with: one step slider drives both,
// showing the base's camera frame, the method's frame, the masked frame the method contrasted against and the
// mask, then each step's executed action (both episodes) per dimension. Uses el / api / view / label (app.js).
"use strict";

const ACTION_DIMS = ["x", "y", "z", "roll", "pitch", "yaw", "gripper"];

function actionChart(base, trial, step) {
  // One small line chart per action dim: the base's actions in grey, the method's in red, the step marked.
  const dims = (trial || base)[0].length;
  const w = 220, h = 90, pad = 4;
  const canvas = el("canvas", { id: "pair-actions", width: String(w * Math.min(dims, 4)),
    height: String((h + 18) * Math.ceil(dims / 4)) });
  const ctx = canvas.getContext("2d");
  ctx.font = "11px system-ui, sans-serif";
  for (let d = 0; d < dims; d++) {
    const x0 = (d % 4) * w, y0 = Math.floor(d / 4) * (h + 18) + 14;
    const values = [...(base || []), ...(trial || [])].map((a) => a[d]);
    const lo = Math.min(...values), hi = Math.max(...values), span = hi - lo || 1;
    const n = Math.max((base || []).length, (trial || []).length);
    const px = (t) => x0 + pad + ((w - 3 * pad) * t) / Math.max(n - 1, 1);
    const py = (v) => y0 + h - pad - ((h - 2 * pad) * (v - lo)) / span;
    ctx.fillStyle = "#333";
    ctx.fillText(ACTION_DIMS[d] || "dim " + d, x0 + pad, y0 - 3);
    ctx.strokeStyle = "#ddd";
    ctx.strokeRect(x0 + pad, y0, w - 3 * pad, h);
    for (const [series, color] of [[base, "#888"], [trial, "#d62728"]]) {
      if (!series) continue;
      ctx.strokeStyle = color;
      ctx.beginPath();
      series.forEach((a, t) => (t ? ctx.lineTo(px(t), py(a[d])) : ctx.moveTo(px(t), py(a[d]))));
      ctx.stroke();
    }
    ctx.strokeStyle = "#1f77b4";
    ctx.beginPath();
    ctx.moveTo(px(step), y0);
    ctx.lineTo(px(step), y0 + h);
    ctx.stroke();
  }
  return canvas;
}

function stepTable(base, trial, step) {
  const at = (s) => (s && step < s.length ? s[step] : null);
  const b = at(base), t = at(trial);
  const dims = (t || b || []).length;
  const fmt = (v) => (v == null ? "-" : v.toFixed(4));
  return el("table", { id: "pair-step" }, el("tr", {}, ...["dim", "base", "method", "method - base"].map((h) =>
    el("th", {}, h))), ...Array.from({ length: dims }, (_, d) => el("tr", {}, el("td", {}, ACTION_DIMS[d] || d),
    el("td", { class: "num" }, fmt(b && b[d])), el("td", { class: "num" }, fmt(t && t[d])),
    el("td", { class: "num" }, b && t ? fmt(t[d] - b[d]) : "-"))));
}

async function pair(trialId) {
  const p = await api("/api/pair/" + encodeURIComponent(trialId));
  const ep = p.trial, base = p.base;
  const s = ep.spec;
  const outcome = (e) => e ? `${e.result.success_any ? "success" : "fail"} (any step), ` +
    `${e.result.success_final ? "success" : "fail"} (final step), ${e.result.steps} steps` : "no paired base in the store";
  const head = [el("h2", {}, `Seed ${s.seed}: ${s.method} beside the base`),
    el("p", {}, `${s.task} / ${s.shift} / ${s.policy}, ${s.method} α=${label(s.alpha)} ` +
      `(${label(s.annotator)} masks, ${label(s.inpainter)})`),
    el("p", { id: "pair-outcomes" }, "base: ", el("a", base ? { href: "#/episode/" + base.trial_id } : {},
      outcome(base)), " · method: ", el("a", { href: "#/episode/" + ep.trial_id }, outcome(ep)))];
  const cams = Object.keys(ep.cameras);
  if (!cams.length || !base || !Object.keys(base.cameras).length) {
    view(...head, el("p", { class: "muted" }, "frames are saved for neither or only one of the two episodes " +
      "(sweep save_frames: true)"));
    return;
  }
  const steps = Math.min(...cams.map((c) => ep.cameras[c].steps), ...cams.map((c) => (base.cameras[c] || {}).steps || 0));
  const slider = el("input", { type: "range", min: "0", max: String(Math.max(steps - 1, 0)), value: "0", id: "pair-slider" });
  const stepLabel = el("span", {}, "step 0");
  const frames = el("div", {});
  const chart = el("div", {}), numbers = el("div", {});
  const img = (id, kind, cam, caption) => {
    const node = el("img", { alt: caption, "data-kind": kind, "data-trial": id });
    node.dataset.cam = cam;
    return [node, el("figure", {}, node, el("figcaption", {}, caption))];
  };
  const figs = [];
  for (const cam of cams) {
    const row = [img(base.trial_id, "original", cam, `base: ${cam}`), img(ep.trial_id, "original", cam, `${s.method}: ${cam}`)];
    for (const kind of ["masked", "overlay"]) {
      if (ep.cameras[cam].kinds.includes(kind)) row.push(img(ep.trial_id, kind, cam, `${s.method}: ${kind}`));
    }
    figs.push(...row.map((r) => r[0]));
    frames.append(el("h3", {}, cam), el("div", { class: "frames" }, ...row.map((r) => r[1])));
  }
  const show = () => {
    const t = Number(slider.value);
    stepLabel.textContent = "step " + t;
    for (const node of figs) {
      node.src = `/frame/${node.dataset.trial}/${encodeURIComponent(node.dataset.cam)}/${node.dataset.kind}/${t}.png`;
    }
    if (base.actions || ep.actions) {
      chart.replaceChildren(actionChart(base.actions, ep.actions, t));
      numbers.replaceChildren(stepTable(base.actions, ep.actions, t));
    }
  };
  slider.addEventListener("input", show);
  view(...head, el("p", {}, slider, " ", stepLabel), frames,
    el("h3", {}, "Executed actions (grey: base, red: " + s.method + ")"), chart, numbers);
  show();
}
