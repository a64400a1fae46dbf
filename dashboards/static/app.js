// The PCD dashboard: hash routes over the read-only JSON API (or the data a static export embeds).
// Every string from the store or a config is put on the page with textContent, never as HTML.
"use strict";

const STATIC = window.PCD_STATIC || null;
const COLORS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf", "#8c564b", "#e377c2"];
let pollTimer = null;

async function api(path) {
  if (STATIC) {
    if (path === "/api/summary") return STATIC.summary;
    if (path === "/api/episodes") return STATIC.episodes;
    if (path === "/api/reliance") return STATIC.reliance;
    if (path === "/api/pooled") return STATIC.pooled;
    if (path === "/api/verdicts") return STATIC.verdicts || {};
    const m = path.match(/^\/api\/study\/(.+)$/);
    if (m && STATIC.studies[decodeURIComponent(m[1])]) return STATIC.studies[decodeURIComponent(m[1])];
    throw new Error("not in this static export: " + path);
  }
  const res = await fetch(path, { cache: "no-store" });
  if (!res.ok) throw new Error(path + ": HTTP " + res.status);
  return res.json();
}

function el(tag, attrs, ...children) {
  const node = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) {
    if (k === "class") node.className = v;
    else if (k.startsWith("on")) node.addEventListener(k.slice(2), v);
    else node.setAttribute(k, v);
  }
  for (const c of children) node.append(c instanceof Node ? c : document.createTextNode(c == null ? "" : String(c)));
  return node;
}

const pct = (r) => (r == null || r.n === 0 || r.rate == null) ? "-" :
  `${(100 * r.rate).toFixed(1)}% [${(100 * r.low).toFixed(1)}, ${(100 * r.high).toFixed(1)}] (${r.k}/${r.n})`;
const label = (v) => v == null ? "-" : String(v);

function view(...nodes) {
  const main = document.getElementById("view");
  main.replaceChildren(...nodes);
}

// -- overview -------------------------------------------------------------------------------------
function progressBar(counts, total) {
  const done = (counts.ok || 0) + (counts.failed || 0);
  const bar = el("div", { class: "progress" }, el("div", {}));
  bar.firstChild.style.width = (total ? (100 * done) / total : 0) + "%";
  return el("span", {}, bar, ` ${counts.ok || 0} ok, ${counts.failed || 0} failed, ` +
    `${counts.running || 0} running, ${counts.pending || 0} pending of ${total}`);
}

let verdicts = null;  // each study's one-line answer: fetched once a page load (the summary itself is polled)

async function overview() {
  const s = await api("/api/summary");
  document.getElementById("store").textContent = s.store;
  const rows = s.studies.map((st) => el("tr", {},
    el("td", {}, el("a", { href: "#/study/" + encodeURIComponent(st.name) }, st.name)),
    el("td", {}, st.study), el("td", {}, st.title), el("td", {}, progressBar(st.counts, st.total)),
    el("td", { class: "verdict", "data-sweep": st.name }, verdicts ? verdicts[st.name] || "" : "…")));
  const outside = Object.entries(s.outside || {});
  const left = outside.length ? el("p", { id: "outside", class: "muted" },
    `and ${outside.reduce((n, [, v]) => n + v, 0)} trials that no sweep's config holds any more (an earlier ` +
    "version of a config: a replaced checkpoint, a dropped arm): kept, left out of every view; " +
    outside.map(([k, v]) => `${v} ${k}`).join(", ")) : "";
  view(el("h2", {}, "Sweep progress"), el("p", { id: "total-progress" }, progressBar(s.counts, s.total)), left,
    el("h2", {}, "Studies"),
    el("table", { id: "studies" }, el("tr", {}, ...["sweep", "study", "title", "progress", "verdict (Holm, paired)"]
      .map((h) => el("th", {}, h))), ...rows),
    el("p", { id: "refresh", class: "muted" }, STATIC ? "static export" : finished(s.counts)
      ? "every trial has finished: not refreshing (reload to look again)" : "live: refreshes every 2 s"));
  if (!STATIC && !finished(s.counts)) pollTimer = setTimeout(route, 2000);
  if (!verdicts) {
    verdicts = await api("/api/verdicts");
    for (const td of document.querySelectorAll("td.verdict")) td.textContent = verdicts[td.dataset.sweep] || "";
  }
}

function finished(counts) {
  // nothing running or waiting: a store no sweep is writing to any more (its page stops polling)
  return !(counts.running || counts.pending);
}

// -- a study ---------------------------------------------------------------------------------------
const FILTERS = [["task", "task"], ["policy", "policy"], ["annotator", "annotation"], ["shift", "scene"],
  ["decoder", "decoder"]];

function seriesOf(rows, plot) {
  const series = new Map();
  for (const r of rows) {
    if (r.method === "base" && plot === "line") continue;
    if (!series.has(r.series)) series.set(r.series, []);
    series.get(r.series).push(r);
  }
  return series;
}

// The study's answer first: one row per arm cell, arm - base in points with its paired 95% interval, the
// placebo (grey) under the arm it controls, Holm-significant cells red, one panel per alpha
// (orchestrator/report/forest.py computes the rows; pcd report draws the same with matplotlib).
function drawForest(canvas, rows) {
  const facets = [...new Set(rows.map((r) => r.facet))];
  const rowH = 18, top = 34, bottom = 34, gap = 24;
  const width = Math.max(640, canvas.parentElement.clientWidth || 900);
  const measure = canvas.getContext("2d");
  measure.font = "11px system-ui, sans-serif";
  const shown = (t) => t.length > 64 ? t.slice(0, 63) + "…" : t;
  const labelW = Math.min(width / (2 * facets.length), 12 + Math.max(...rows.map((r) => measure.measureText(shown(r.label)).width)));
  const panelW = Math.max(160, (width - 24 - gap * (facets.length - 1)) / facets.length - labelW);  // 24: the last tick
  const most = Math.max(1, ...facets.map((f) => rows.filter((r) => r.facet === f).length));
  const dpr = window.devicePixelRatio || 1;
  canvas.width = width * dpr; canvas.height = (top + bottom + rowH * most) * dpr;
  canvas.style.width = width + "px"; canvas.style.height = (top + bottom + rowH * most) + "px";
  const ctx = canvas.getContext("2d");
  ctx.scale(dpr, dpr);
  ctx.font = "11px system-ui, sans-serif";
  const lo = Math.min(-5, ...rows.map((r) => r.low)), hi = Math.max(5, ...rows.map((r) => r.high));
  facets.forEach((facet, k) => {
    const x0 = k * (labelW + panelW + gap) + labelW;
    const px = (v) => x0 + ((v - lo) / (hi - lo)) * panelW;
    const these = rows.filter((r) => r.facet === facet);
    ctx.fillStyle = "#1d1d1f"; ctx.textAlign = "center"; ctx.fillText(facet, x0 + panelW / 2, 14);
    ctx.strokeStyle = "#000"; ctx.lineWidth = 1;
    ctx.beginPath(); ctx.moveTo(px(0), top - 6); ctx.lineTo(px(0), top + rowH * these.length); ctx.stroke();
    these.forEach((r, i) => {
      const y = top + rowH * i + rowH / 2;
      const colour = r.placebo ? "#999" : r.significant ? "#d62728" : "#1f77b4";
      ctx.fillStyle = "#333"; ctx.textAlign = "right";
      ctx.fillText(shown(r.label), x0 - 6, y + 4);
      ctx.strokeStyle = colour; ctx.lineWidth = 2;
      ctx.beginPath(); ctx.moveTo(px(r.low), y); ctx.lineTo(px(r.high), y); ctx.stroke();
      ctx.fillStyle = colour; ctx.beginPath(); ctx.arc(px(r.diff), y, r.significant ? 4.5 : 3.5, 0, 2 * Math.PI);
      ctx.fill();
    });
    ctx.fillStyle = "#555"; ctx.textAlign = "center";
    const yAxis = top + rowH * these.length + 14;
    for (const v of [lo, 0, hi]) ctx.fillText(`${v > 0 ? "+" : ""}${Math.round(v)}`, px(v), yAxis);
    ctx.fillText("points vs base (paired 95% CI)", x0 + panelW / 2, yAxis + 14);
  });
}

function drawChart(canvas, data, rows) {
  if (window.PCD_CHART) window.PCD_CHART.destroy();
  const series = seriesOf(rows, data.plot);
  const datasets = [];
  let labels;
  if (data.plot === "line") {
    labels = [...new Set(rows.filter((r) => r.method !== "base").map((r) => Number(r.x)))].sort((a, b) => a - b);
    let i = 0;
    for (const [name, rs] of series) {
      const c = COLORS[i++ % COLORS.length];
      const at = (x, key) => { const r = rs.find((q) => Number(q.x) === x); return r ? r.any_step[key] : null; };
      datasets.push({ label: name, data: labels.map((x) => at(x, "rate")), borderColor: c, backgroundColor: c });
      datasets.push({ label: name + " CI low", data: labels.map((x) => at(x, "low")), borderWidth: 0, pointRadius: 0 });
      datasets.push({ label: name + " 95% CI", data: labels.map((x) => at(x, "high")), borderWidth: 0, pointRadius: 0,
        fill: "-1", backgroundColor: c + "33" });
    }
    for (const r of rows.filter((q) => q.method === "base")) {
      datasets.push({ label: "base " + r.series, data: labels.map(() => r.any_step.rate), borderDash: [6, 4],
        borderColor: "#888", pointRadius: 0 });
    }
  } else {
    labels = [...new Set(rows.map((r) => label(r.x)))];
    let i = 0;
    for (const [name, rs] of series) {
      const c = COLORS[i++ % COLORS.length];
      const at = (x) => rs.find((q) => label(q.x) === x);
      if (data.plot === "overhead") {
        datasets.push({ label: name + " policy ms", data: labels.map((x) => at(x) ? at(x).policy_ms : null),
          backgroundColor: c });
      } else {
        datasets.push({ label: name, data: labels.map((x) => at(x) ? at(x).any_step.rate : null), backgroundColor: c,
          ci: labels.map((x) => at(x) ? [at(x).any_step.low, at(x).any_step.high] : null) });
      }
    }
  }
  const whiskers = {  // 95% CI whiskers on bars: each bar dataset may carry ci: [[low, high] | null]
    id: "ciWhiskers",
    afterDatasetsDraw(chart) {
      const { ctx, scales: { y } } = chart;
      chart.data.datasets.forEach((ds, i) => {
        if (!ds.ci || chart.getDatasetMeta(i).hidden) return;
        chart.getDatasetMeta(i).data.forEach((bar, j) => {
          const ci = ds.ci[j];
          if (!ci || ci[0] == null) return;
          const top = y.getPixelForValue(ci[1]), bottom = y.getPixelForValue(ci[0]);
          ctx.save();
          ctx.strokeStyle = "#222";
          ctx.lineWidth = 1.2;
          ctx.beginPath();
          ctx.moveTo(bar.x, top); ctx.lineTo(bar.x, bottom);
          ctx.moveTo(bar.x - 5, top); ctx.lineTo(bar.x + 5, top);
          ctx.moveTo(bar.x - 5, bottom); ctx.lineTo(bar.x + 5, bottom);
          ctx.stroke();
          ctx.restore();
        });
      });
    },
  };
  const yTitle = data.plot === "overhead" ? "policy ms per decision" : "success, any step";
  window.PCD_CHART = new Chart(canvas, {
    type: data.plot === "line" ? "line" : "bar",
    data: { labels, datasets },
    plugins: [whiskers],
    options: { animation: false, responsive: true, maintainAspectRatio: false,
      scales: { y: { title: { display: true, text: yTitle }, ...(data.plot === "overhead" ? {} : { min: 0, max: 1 }) },
        x: { title: { display: true, text: data.x_label } } },
      plugins: { legend: { labels: { filter: (item) => !item.text.endsWith("CI low") } } } },
  });
}

function pairedDiff(d) {
  if (d == null) return "-";
  const pts = (v) => `${v >= 0 ? "+" : ""}${(100 * v).toFixed(1)}`;
  return `${pts(d.diff)} [${pts(d.low)}, ${pts(d.high)}] (${d.b}-/${d.c}+)`;
}

function studyTable(rows, xLabel, xRepeats, predicted) {
  // A study whose x is the scene, task, policy or method leaves its own column out: it would repeat one.
  // "predicted": the committed prediction, for a study run against one (the positive control).
  const heads = ["task", "scene", "policy", "method", ...(xRepeats ? [] : [xLabel]), "setting",
    ...(predicted ? ["predicted"] : []), "success any-step [95% CI]", "success final-step [95% CI]", "gain any-step",
    "paired diff any-step [95% CI]", "McNemar p (any)", "Holm p (any)", "pairs", "mask fail", "PCD fallback",
    "policy ms", "step ms", "ms: render / physics / policy / mask / transport / queue", "policy MB",
    "saliency in objects"];
  return el("table", { id: "study-table" }, el("tr", {}, ...heads.map((h) => el("th", {}, h))),
    ...rows.map((r) => el("tr", {},
      el("td", {}, r.task), el("td", {}, r.stand_ins ? `${r.shift} (${r.stand_ins})` : r.shift), el("td", {}, r.policy),
      el("td", {}, r.method),
      ...(xRepeats ? [] : [el("td", {}, label(r.x))]), el("td", {}, r.setting),
      ...(predicted ? [el("td", { class: "num" }, r.predicted == null ? "-" : `${(100 * r.predicted).toFixed(0)}%`)] : []),
      el("td", { class: "num" }, pct(r.any_step)), el("td", { class: "num" }, pct(r.final_step)),
      el("td", { class: "num" }, r.gain_any == null ? "-" : `${r.gain_any >= 0 ? "+" : ""}${(100 * r.gain_any).toFixed(0)}%`),
      el("td", { class: "num", title: "method - base on the shared seeds, points; Newcombe's paired 95% interval; " +
        "(b-/c+) pairs lost / won" }, pairedDiff(r.diff_any)),
      el("td", { class: "num" }, r.p_any == null ? "-" : Number(r.p_any).toPrecision(3)),
      el("td", { class: "num", title: "Holm-adjusted over the study's cells" },
        r.p_holm_any == null ? "-" : Number(r.p_holm_any).toPrecision(3)),
      el("td", { class: "num" }, r.pairs), el("td", { class: "num" }, (100 * r.mask_failure_rate).toFixed(1) + "%"),
      el("td", { class: "num", title: "share of PCD steps where a default-preset safeguard decided" },
        r.pcd_fallback == null ? "-" : (100 * r.pcd_fallback).toFixed(1) + "%"),
      el("td", { class: "num" }, r.policy_ms.toFixed(1)), el("td", { class: "num" }, r.step_ms.toFixed(1)),
      el("td", { class: "num", title: "ms per step, by stage" }, r.budget_ms == null ? "-" :
        ["render", "physics", "policy", "mask", "transport", "queue"].map((k) => r.budget_ms[k].toFixed(1)).join(" / ")),
      el("td", { class: "num" }, r.policy_rss_mb ? r.policy_rss_mb.toFixed(0) : "-"),
      el("td", { class: "num" }, r.saliency_in_objects == null ? "-" :
        `${(100 * r.saliency_in_objects).toFixed(1)}% (n=${r.saliency_episodes})`))));
}

async function study(name) {
  const data = await api("/api/study/" + encodeURIComponent(name));
  const selects = {};
  const filterBox = el("div", { class: "filters" });
  for (const [key, title] of FILTERS) {
    const values = [...new Set(data.rows.map((r) => label(r[key])))].sort();
    const sel = el("select", { id: "filter-" + key }, el("option", { value: "" }, "all"),
      ...values.map((v) => el("option", { value: v }, v)));
    selects[key] = sel;
    filterBox.append(el("label", {}, title + " ", sel));
  }
  const canvas = el("canvas", { id: "chart" });
  const tableBox = el("div", { class: "table-scroll" });  // wide tables scroll in their box, not the page
  function render() {
    const rows = data.rows.filter((r) => FILTERS.every(([k]) => !selects[k].value || label(r[k]) === selects[k].value
      || ((k === "annotator" || k === "decoder") && r.method === "base")));
    tableBox.replaceChildren(studyTable(rows, data.x_label, data.x_repeats, data.predicted));
    drawChart(canvas, data, rows);
  }
  for (const sel of Object.values(selects)) sel.addEventListener("change", render);
  const forest = (data.forest || []).length ? el("canvas", { id: "forest" }) : null;
  view(el("h2", { id: "study-title" }, data.title), el("p", { id: "verdict" }, data.verdict || ""),
    forest ? el("div", { class: "forest-box" }, forest) : "", el("p", { class: "muted" }, `sweep ${data.name}: `,
    progressBar(data.counts, data.total)), filterBox, el("div", { class: "chart-box" }, canvas), tableBox,
    el("p", { class: "muted" }, "Success: share of episodes, Wilson 95% intervals; gain: relative to the base cell " +
      "(same task, scene, policy); paired diff: method - base in points on the seeds they share, Newcombe's paired " +
      "95% interval, (b-/c+) the pairs lost / won; p: exact McNemar test on those seeds, and Holm-adjusted over " +
      "the study's cells."), ...cueCost(data.cue_cost || []), ...mechanismTable(data.rows));
  render();
  if (forest) drawForest(forest, data.forest);
}

function mechanismTable(rows) {
  // What each cell's episodes did with the task's objects (report.cells.mechanism); cells whose trials
  // were stored before these fields existed have none and are left out.
  const have = rows.filter((r) => r.mechanism);
  if (!have.length) return [];
  const num = (v, scale = 1, digits = 1) => (v == null ? "-" : (scale * v).toFixed(digits));
  const heads = ["task", "scene", "policy", "arm", "trials", "grasped", "first grasp (step)", "held at end",
    "closest gripper-object (cm)", "final object-target (cm)", "|PCD - base| translation: mean / p90",
    "|PCD - base| gripper: mean / p90", "safeguards (steps)"];
  return [el("h3", {}, "What the episodes did with the task's objects"),
    el("div", { class: "table-scroll" }, el("table", { id: "mechanism" },
      el("tr", {}, ...heads.map((h) => el("th", {}, h))),
      ...have.map((r) => {
        const m = r.mechanism;
        const by = m.fallback_by == null ? "-" :
          Object.entries(m.fallback_by).map(([k, v]) => `${k} ${(100 * v).toFixed(1)}%`).join(", ") || "none";
        return el("tr", {}, el("td", {}, r.task), el("td", {}, r.shift), el("td", {}, r.policy),
          el("td", {}, label(r.x)), el("td", { class: "num" }, m.trials),
          el("td", { class: "num" }, num(m.grasped, 100, 0) + "%"), el("td", { class: "num" }, num(m.first_grasp_step)),
          el("td", { class: "num" }, num(m.held_at_end, 100, 0) + "%"),
          el("td", { class: "num" }, num(m.closest_gripper_m, 100)), el("td", { class: "num" }, num(m.final_target_m, 100)),
          el("td", { class: "num" }, `${num(m.dev_translation_mean, 1, 4)} / ${num(m.dev_translation_p90, 1, 4)}`),
          el("td", { class: "num" }, `${num(m.dev_gripper_mean, 1, 3)} / ${num(m.dev_gripper_p90, 1, 3)}`),
          el("td", {}, by));
      }))),
    el("p", { class: "muted" }, "grasped: share of episodes that grasped the source object; distances: means over " +
      "the episodes; |PCD - base|: per episode the mean and 90th percentile over its steps of the executed " +
      "action's distance from the same step's base action, averaged; safeguards: share of steps a decoder " +
      "safeguard decided, by safeguard.")];
}

function cueCost(rows) {
  // The base policy on a training scene and on its cue-broken twin, paired by seed (report.cue_cost).
  if (!rows.length) return [];
  const heads = ["task", "policy", "training scene", "cue broken", "pairs", "success: training → broken",
    "paired diff, points [95% CI]", "won training / broken only", "McNemar p"];
  const pts = (x) => `${x >= 0 ? "+" : ""}${(100 * x).toFixed(1)}`;
  return [el("h3", {}, "What breaking the cue costs the base policy"), el("div", { class: "table-scroll" },
    el("table", { id: "cue-cost" }, el("tr", {}, ...heads.map((h) => el("th", {}, h))),
      ...rows.map((r) => el("tr", {}, el("td", {}, r.task), el("td", {}, r.policy), el("td", {}, r.scene),
        el("td", {}, r.broken), el("td", { class: "num" }, r.pairs),
        el("td", { class: "num" }, `${(100 * r.train_rate).toFixed(1)}% → ${(100 * r.broken_rate).toFixed(1)}%`),
        el("td", { class: "num" }, `${pts(r.diff)} [${pts(r.low)}, ${pts(r.high)}]`),
        el("td", { class: "num" }, `${r.b} / ${r.c}`), el("td", { class: "num" }, r.p.toPrecision(2))))))];
}

// -- episodes ------------------------------------------------------------------------------------
async function episodes() {
  // Sorted by cell, then seed (the server's order); filtered by cell and by outcome.
  const eps = await api("/api/episodes");
  const heads = ["trial", "task", "scene", "policy", "method", "setting", "seed", "any-step", "final-step", ""];
  const cells = [...new Set(eps.map((e) => e.cell))];
  const cellSel = el("select", { id: "filter-cell" }, el("option", { value: "" }, "all"),
    ...cells.map((c) => el("option", { value: c }, c)));
  const outcomeSel = el("select", { id: "filter-outcome" }, el("option", { value: "" }, "all"),
    el("option", { value: "success" }, "success (any step)"), el("option", { value: "fail" }, "fail (any step)"));
  const box = el("div", { class: "table-scroll" });
  function render() {
    const shown = eps.filter((e) => (!cellSel.value || e.cell === cellSel.value) &&
      (!outcomeSel.value || (outcomeSel.value === "success") === Boolean(e.success_any)));
    box.replaceChildren(el("table", { id: "episodes" }, el("tr", {}, ...heads.map((h) => el("th", {}, h))),
      ...shown.map((e) => el("tr", {},
        el("td", {}, e.frames && !STATIC ? el("a", { href: "#/episode/" + e.trial_id }, e.trial_id) : e.trial_id),
        el("td", {}, e.task), el("td", {}, e.shift), el("td", {}, e.policy), el("td", {}, e.method),
        el("td", {}, e.setting), el("td", { class: "num" }, e.seed),
        el("td", { class: e.success_any ? "ok" : "fail" }, e.success_any ? "success" : "fail"),
        el("td", { class: e.success_final ? "ok" : "fail" }, e.success_final ? "success" : "fail"),
        el("td", {}, e.frames && !STATIC && !e.baseline ? el("a", { href: "#/pair/" + e.trial_id },
          "beside its base") : "")))));
  }
  cellSel.addEventListener("change", render);
  outcomeSel.addEventListener("change", render);
  view(el("h2", {}, "Episodes"), el("div", { class: "filters" }, el("label", {}, "cell ", cellSel),
    el("label", {}, "outcome ", outcomeSel)), box);
  render();
}

async function episode(trialId) {
  const ep = await api("/api/episode/" + encodeURIComponent(trialId));
  const spec = el("table", { id: "episode-spec" }, ...Object.entries(ep.spec).map(([k, v]) =>
    el("tr", {}, el("th", {}, k), el("td", {}, label(v)))));
  const blocks = [];
  for (const [cam, info] of Object.entries(ep.cameras)) {
    const slider = el("input", { type: "range", min: "0", max: String(info.steps - 1), value: "0", id: "step-" + cam });
    const stepLabel = el("span", {}, "step 0");
    const figs = info.kinds.map((kind) => {
      const img = el("img", { alt: `${cam} ${kind}`, "data-kind": kind });
      return [kind, img, el("figure", {}, img, el("figcaption", {}, kind))];
    });
    const show = () => {
      stepLabel.textContent = "step " + slider.value;
      for (const [kind, img] of figs) img.src = `/frame/${trialId}/${encodeURIComponent(cam)}/${kind}/${slider.value}.png`;
    };
    slider.addEventListener("input", show);
    blocks.push(el("h3", {}, cam), el("p", {}, slider, " ", stepLabel), el("div", { class: "frames" }, ...figs.map((f) => f[2])));
    setTimeout(show, 0);
  }
  const res = ep.result || {};
  const sal = ep.saliency ? Object.entries(ep.saliency.mass_in_objects).map(([k, v]) =>
    `${k} frames ${(100 * v).toFixed(1)}%`).join(", ") : null;
  view(el("h2", {}, "Episode " + trialId),
    el("p", { id: "saliency-summary" }, sal ? "saliency mass inside the task objects: " + sal :
      "no saliency computed (pcd saliency STORE)"), el("p", {}, `any-step success: ${label(res.success_any)}, ` +
    `final-step success: ${label(res.success_final)}, steps: ${label(res.steps)}, mask failures: ${label(res.mask_failures)}`),
    ...(blocks.length ? blocks : [el("p", { class: "muted" }, "no frames saved for this trial (sweep save_frames: true)")]),
    !ep.baseline && blocks.length ? el("p", {}, el("a", { href: "#/pair/" + trialId, id: "pair-link" },
      "this seed beside its base episode")) : "",
    el("h3", {}, "trial"), spec);
}

// -- object reliance (pcd reliance) ------------------------------------------------------------------
async function reliance() {
  const r = await api("/api/reliance");
  if (!r.rows.length) {
    view(el("h2", {}, "Object reliance"), el("p", { class: "muted" }, "no checks in this store (pcd reliance CONFIG)"));
    return;
  }
  const rows = r.rows.map((cells, k) => el("tr", r.row_flags[k] ? { class: "flagged" } : {},
    ...cells.map((c, i) => el("td", i >= 5 && i <= 8 ? { class: "num" } : {}, c))));
  view(el("h2", {}, "Object reliance (pre-study check)"),
    el("p", {}, "The policy's xy action regressed on the direction to the true object and on the direction the " +
      "spurious cue implies, for the original image, the object-masked image and PCD; 95% bootstrap intervals. " +
      "An object weight whose interval reaches 0: PCD has nothing to amplify."),
    el("p", { id: "flagged" }, r.flagged.length ? "flagged: " + r.flagged.join(", ") : "no policy flagged"),
    el("h3", {}, "Per check setting and family"),
    el("table", { id: "reliance-settings" }, el("tr", {}, ...r.setting_headers.map((h) => el("th", {}, h))),
      ...r.settings.map((cells) => el("tr", {}, ...cells.map((c, i) => el("td", i === 2 || i === 3 ? { class: "num" } : {}, c))))),
    el("h3", {}, "Every check"),
    el("table", { id: "reliance" }, el("tr", {}, ...r.headers.map((h) => el("th", {}, h))), ...rows));
}

// -- pooled by alpha ----------------------------------------------------------------------------------
async function pooled() {
  const p = await api("/api/pooled");
  view(el("h2", {}, "Every paired PCD cell, pooled by α (GT masks, β = 0)"),
    p.rows.length ? el("table", { id: "pooled" }, el("tr", {}, ...p.headers.map((h) => el("th", {}, h))),
      ...p.rows.map((cells) => el("tr", {}, ...cells.map((c, i) => el("td", i > 0 ? { class: "num" } : {}, c)))))
      : el("p", { class: "muted" }, "no PCD cell with a paired base in this store"),
    el("p", { class: "muted" }, "Each PCD episode paired with the base episode of its task, scene, policy and seed; " +
      "Newcombe's paired 95% interval, exact McNemar p. Cells share policies and seeds: a summary of the store, " +
      "not a test of one cell."));
}

// -- routing -----------------------------------------------------------------------------------------
async function route() {
  clearTimeout(pollTimer);
  const hash = location.hash || "#/";
  try {
    let m;
    if ((m = hash.match(/^#\/study\/(.+)$/))) await study(decodeURIComponent(m[1]));
    else if (hash === "#/episodes") await episodes();
    else if (hash === "#/pooled") await pooled();
    else if (hash === "#/reliance") await reliance();
    else if ((m = hash.match(/^#\/episode\/([0-9a-f]{16})$/))) await episode(m[1]);
    else if ((m = hash.match(/^#\/pair\/([0-9a-f]{16})$/))) await pair(m[1]);
    else await overview();
  } catch (err) {
    view(el("p", { class: "fail" }, "could not load: " + err.message));
  }
  document.body.setAttribute("data-ready", hash);
}

window.addEventListener("hashchange", route);
route();
