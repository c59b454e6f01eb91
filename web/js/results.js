// The results page: the study summary per scenario (GET /api/study/results) as a table and a
// plot of distance per controller, the summary and per-trial CSV downloads, and the trials
// with their replays and recordings; the mode control picks free, study or both for all of them.

import { api, showError } from "./api.js";
import { controllerKey, controllerLabel as label, endReasonLabel, isHuman } from "./vocab.js";

const $ = (id) => document.getElementById(id);
const SVG = "http://www.w3.org/2000/svg";

function el(tag, attrs = {}, text = "") {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  if (text) e.textContent = text;
  return e;
}

function svg(tag, attrs = {}, text = "") {
  const e = document.createElementNS(SVG, tag);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, String(v));
  if (text) e.textContent = text;
  return e;
}

function kindChip(controller) {
  const human = isHuman(controller);
  return el("span", { class: `kind ${human ? "human" : "agent"}` }, human ? "human" : "agent");
}

function table(scenario) {
  const t = el("table", { class: "results-table" });
  const head = el("tr");
  for (const h of ["controller", "trials", "successes", "success rate", "best m", "mean m", "mean sim s"]) {
    head.append(el("th", {}, h));
  }
  t.append(head);
  for (const c of scenario.controllers) {
    const row = el("tr", { class: isHuman(c.controller) ? "human" : "agent", "data-controller": controllerKey(c.controller) });
    const name = el("td", {}, label(c.controller));
    name.append(kindChip(c.controller));
    row.append(name);
    const cells = [
      c.trials,
      c.successes,
      `${(c.success_rate * 100).toFixed(0)}%`,
      c.best_distance_m.toFixed(2),
      c.mean_distance_m.toFixed(2),
      c.mean_sim_s.toFixed(1),
    ];
    for (const v of cells) row.append(el("td", { class: "num" }, String(v)));
    t.append(row);
  }
  return t;
}

/** Horizontal bars: mean distance per controller, a tick at the best one. */
function plot(scenario) {
  const rows = scenario.controllers;
  const labelW = 170;
  const w = 460;
  const barH = 18;
  const gap = 10;
  const top = 8;
  const h = top + rows.length * (barH + gap) + 26;
  const max = Math.max(0.5, ...rows.map((c) => c.best_distance_m)) * 1.08;
  const x = (m) => labelW + (m / max) * (w - labelW - 14);
  const s = svg("svg", { class: "plot", viewBox: `0 0 ${w} ${h}`, role: "img", "aria-label": `distance per controller on ${scenario.scenario}` });
  rows.forEach((c, i) => {
    const y = top + i * (barH + gap);
    const human = isHuman(c.controller);
    s.append(svg("text", { x: labelW - 8, y: y + barH * 0.7, "text-anchor": "end" }, label(c.controller)));
    s.append(svg("rect", {
      class: `bar ${human ? "bar-human" : "bar-agent"}`,
      x: labelW,
      y,
      width: Math.max(1, x(c.mean_distance_m) - labelW),
      height: barH,
      rx: 3,
    }));
    s.append(svg("line", { class: "best", x1: x(c.best_distance_m), x2: x(c.best_distance_m), y1: y - 2, y2: y + barH + 2 }));
    s.append(svg("text", { x: x(c.best_distance_m) + 5, y: y + barH * 0.7 }, `${c.mean_distance_m.toFixed(2)} m`));
  });
  const axisY = h - 20;
  s.append(svg("line", { class: "axis", x1: labelW, x2: w - 10, y1: axisY, y2: axisY }));
  const step = max > 4 ? 1 : max > 2 ? 0.5 : 0.25;
  for (let m = 0; m <= max; m += step) {
    s.append(svg("line", { class: "axis", x1: x(m), x2: x(m), y1: axisY, y2: axisY + 4 }));
    s.append(svg("text", { x: x(m), y: axisY + 15, "text-anchor": "middle" }, `${m}`));
  }
  s.append(svg("text", { x: w - 10, y: axisY - 4, "text-anchor": "end" }, "mean distance (m), | best"));
  return s;
}

/** The mode chosen (`free`, `study`), or "" for both. */
const chosenMode = () => $("filter-mode").value;

/** `path` with `?mode=` when one mode is chosen. */
function withMode(path) {
  const mode = chosenMode();
  return mode ? `${path}?${new URLSearchParams({ mode })}` : path;
}

async function loadResults() {
  $("csv").href = withMode("/api/study/results.csv");
  $("trials-csv").href = withMode("/api/trials.csv");
  let results;
  try {
    results = await api.results(chosenMode());
  } catch (e) {
    showError(e, "Cannot load the results");
    $("scenarios").replaceChildren(el("p", { class: "empty" }, "The results could not be loaded."));
    return;
  }
  if (results.length === 0) {
    $("scenarios").replaceChildren(el("p", { class: "empty" }, "No trials yet: every finished episode is recorded."));
    return;
  }
  $("scenarios").replaceChildren(
    ...results.map((sc) => {
      const card = el("section", { class: "card", "data-scenario": sc.scenario });
      card.append(el("h2", {}, sc.scenario));
      const body = el("div", { class: "scenario-results" });
      body.append(table(sc), plot(sc));
      card.append(body);
      return card;
    }),
  );
  for (const card of $("scenarios").children) card.style.marginBottom = "16px";
}

async function loadTrials() {
  const query = { limit: 200 };
  const mode = chosenMode();
  const operator = $("filter-operator").value.trim();
  if (mode) query.mode = mode;
  if (operator) query.operator = operator;
  let trials;
  try {
    trials = await api.trials(query);
  } catch (e) {
    showError(e, "Cannot load the trials");
    return;
  }
  const t = $("trials");
  t.replaceChildren();
  const head = el("tr");
  for (const h of ["ended", "operator", "scenario", "seed", "controller", "mode", "distance m", "result", "sim s", "wall s", "inputs", "replay and recording"]) {
    head.append(el("th", {}, h));
  }
  t.append(head);
  if (trials.length === 0) {
    const row = el("tr");
    row.append(el("td", { colspan: 12, class: "empty" }, "No trials match."));
    t.append(row);
    return;
  }
  for (const tr of trials) {
    const row = el("tr", { class: isHuman(tr.controller) ? "human" : "agent", "data-session": tr.session_id, "data-trial": tr.id });
    row.append(el("td", {}, new Date(tr.ended_at_ms).toLocaleString()));
    row.append(el("td", {}, tr.operator || "—"));
    row.append(el("td", {}, tr.scenario));
    row.append(el("td", { class: "num" }, String(tr.seed)));
    const ctl = el("td", {}, label(tr.controller));
    ctl.append(kindChip(tr.controller));
    row.append(ctl);
    row.append(el("td", {}, tr.mode));
    row.append(el("td", { class: "num" }, tr.distance_m.toFixed(2)));
    row.append(el("td", { class: tr.success ? "success" : "failure" }, tr.success ? "success" : endReasonLabel(tr.end_reason, tr.end_detail)));
    row.append(el("td", { class: "num" }, tr.sim_s.toFixed(1)));
    row.append(el("td", { class: "num" }, tr.wall_s.toFixed(1)));
    row.append(el("td", { class: "num" }, String(tr.inputs)));
    // A trial with a replay links its episode's replay and recording; older ones the session's.
    const rrd = tr.replay ? `/api/replays/${encodeURIComponent(tr.replay)}/recording.rrd` : `/api/sessions/${encodeURIComponent(tr.session_id)}/recording.rrd`;
    const name = tr.replay || tr.session_id;
    const cell = el("td");
    if (tr.replay) cell.append(el("a", { class: "replay", href: `index.html#replay=${encodeURIComponent(tr.replay)}` }, "Replay"), " ");
    cell.append(el("a", { class: "recording", href: rrd, download: `${name}.rrd` }, `${name}.rrd`));
    row.append(cell);
    t.append(row);
  }
}

function load() {
  loadResults();
  loadTrials();
}

$("refresh").addEventListener("click", load);
$("filter-mode").addEventListener("change", load);
$("filter-operator").addEventListener("change", loadTrials);
load();
