// The panels beside the 3D view: the depth image as the agents see it, the episode's status
// and time, progress and reward, the skill and a timeline of the master's choices, joints,
// wheels, the commands sent, and the event log. The actuators' names, the joints' ranges, the
// wheels' top speed and the force that counts as contact come from the session's scene.

import { positionAction } from "./teleop.js";
import { controllerLabel, endReasonLabel } from "./vocab.js";

const SKILL_COLORS = { "clamp-drive": "#4fb3ff", "enter-turn": "#f2b84b", "exit-turn": "#c792ea" };
const $ = (id) => document.getElementById(id);

function fmt(x, digits = 2) {
  return Number.isFinite(x) ? x.toFixed(digits) : "—";
}

export function formatSeconds(s) {
  if (!Number.isFinite(s)) return "—";
  const m = Math.floor(s / 60);
  const r = s - m * 60;
  return m > 0 ? `${m}:${r.toFixed(1).padStart(4, "0")}` : `${r.toFixed(1)} s`;
}

/** A horizontal meter: the bar grows from the centre for signed values in [-1, 1]. */
function meter() {
  const el = document.createElement("div");
  el.className = "meter";
  const bar = document.createElement("i");
  el.append(bar);
  return { el, set: (v) => setMeter(bar, v) };
}

function setMeter(bar, v) {
  const x = Math.max(-1, Math.min(1, Number.isFinite(v) ? v : 0));
  const tenths = (percent) => Math.round(percent * 10) / 10;
  bar.style.left = `${tenths(x >= 0 ? 50 : 50 + x * 50)}%`;
  bar.style.width = `${tenths(Math.abs(x) * 50)}%`;
}

function cell(row, className = "") {
  const td = document.createElement("td");
  if (className) td.className = className;
  row.append(td);
  return td;
}

/**
 * Draws a depth image into `canvas` as grey levels of the value the agents get, distance
 * over range (0 black, 1 white). `contrast` spreads the near range (square root of the value).
 */
export function drawDepth(canvas, depth, contrast) {
  const { width, height, mm, max_range_m: range } = depth;
  if (canvas.width !== width || canvas.height !== height) {
    canvas.width = width;
    canvas.height = height;
  }
  const ctx = canvas.getContext("2d");
  const img = ctx.createImageData(width, height);
  const full = range * 1000;
  for (let i = 0; i < width * height; i++) {
    const v = Math.max(0, Math.min(1, mm[i] / full));
    const shade = Math.round(255 * (contrast ? Math.sqrt(v) : v));
    img.data[4 * i] = shade;
    img.data[4 * i + 1] = shade;
    img.data[4 * i + 2] = Math.min(255, shade + 12);
    img.data[4 * i + 3] = 255;
  }
  ctx.putImageData(img, 0, 0);
}

/** Canvas sizes in CSS pixels, kept by a ResizeObserver so drawing never forces a layout. */
const sizes = new WeakMap();
const resized = new ResizeObserver((entries) => {
  for (const e of entries) sizes.set(e.target, e.contentRect);
});

function sizeCanvas(canvas) {
  if (!sizes.has(canvas)) {
    sizes.set(canvas, { width: canvas.clientWidth, height: canvas.clientHeight });
    resized.observe(canvas);
  }
  const box = sizes.get(canvas);
  const ratio = window.devicePixelRatio || 1;
  const w = Math.max(1, Math.round(box.width * ratio));
  const h = Math.max(1, Math.round(box.height * ratio));
  if (canvas.width !== w || canvas.height !== h) {
    canvas.width = w;
    canvas.height = h;
  }
  return { w, h, ratio };
}

export class Panels {
  constructor() {
    this.joints = [];
    this.wheels = [];
    this.commands = [];
    this.contrast = true;
    for (const b of $("depth-looks").children) {
      b.addEventListener("click", () => {
        this.contrast = b.dataset.depth === "contrast";
        for (const other of $("depth-looks").children) other.classList.toggle("on", other === b);
        this.rendered = null;
        this.render();
      });
    }
    this.reset();
  }

  /** Builds the joint and wheel tables and the command bars for the scene's `actuators`. */
  buildActuators(actuators) {
    const joints = actuators.filter((a) => a.kind === "joint");
    const wheels = actuators.filter((a) => a.kind === "wheel");
    this.joints = this.buildTable($("joints"), ["", "angle", "", "rad/s", "mode"], joints, "span");
    this.wheels = this.buildTable($("wheels"), ["", "speed", "rad/s", "N", ""], wheels, "i");
    const box = $("commands");
    box.replaceChildren();
    this.commands = actuators.map((a) => {
      const label = document.createElement("span");
      label.textContent = a.name;
      const m = meter();
      const value = document.createElement("b");
      value.textContent = "0.00";
      box.append(label, m.el, value);
      return { label, m, value };
    });
  }

  /** One row per actuator in `actuators` (its name, a meter, three cells, a `tag` element in the last). */
  buildTable(table, headers, actuators, tag) {
    table.replaceChildren();
    const head = document.createElement("tr");
    for (const h of headers) {
      const th = document.createElement("th");
      th.textContent = h;
      head.append(th);
    }
    table.append(head);
    return actuators.map((actuator) => {
      const row = document.createElement("tr");
      cell(row).textContent = actuator.name;
      const m = meter();
      cell(row).append(m.el);
      const cells = [cell(row, "num"), cell(row, "num"), cell(row)];
      const el = document.createElement(tag);
      cells[2].append(el);
      table.append(row);
      return { actuator, m, cells, tag: el };
    });
  }

  /** Forgets the episode: a new session or scene. */
  reset() {
    this.latest = null;
    this.rendered = null;
    this.timeline = [];
    this.rewards = [];
    this.lastSim = -1;
    this.wallStart = performance.now();
    $("skill-log").replaceChildren();
    $("skill").textContent = "—";
    $("skill").style.background = "";
    for (const id of ["sim-time", "wall-time", "steps", "controller-name", "inputs", "end-reason", "progress", "distance", "reward"]) {
      $(id).textContent = "—";
    }
    $("status").textContent = "—";
    $("status").className = "badge";
    $("progress-bar").style.width = "0";
    this.drawTimeline(0);
    this.drawRewards();
  }

  setScene(scene) {
    const d = scene.depth;
    $("depth-meta").textContent = d ? `${d.width}×${d.height}, ${d.fov_deg}°` : "not rendered";
    $("depth-range").textContent = d ? `${d.max_range_m} m` : "far";
    this.networkLength = scene.network_length_m;
    this.contactN = scene.contact_threshold_n;
    this.buildActuators(scene.actuators);
  }

  /** Takes every frame: the skill timeline and the reward history see them all. */
  update(f) {
    if (f.sim_time_s < this.lastSim - 1e-6) this.reset();
    this.lastSim = f.sim_time_s;
    this.rewards.push(f.reward);
    if (this.rewards.length > 400) this.rewards.shift();
    this.recordSkill(f);
    this.latest = f;
  }

  /** Draws the latest frame, if it has not been drawn (called a few times a second). */
  render() {
    const f = this.latest;
    if (!f || f === this.rendered) return;
    this.rendered = f;
    if (f.depth) {
      drawDepth($("depth"), f.depth, this.contrast);
      drawDepth($("study-depth"), f.depth, this.contrast);
      const nearest = Math.min(...f.depth.mm);
      $("depth-meta").textContent = `${f.depth.width}×${f.depth.height}, nearest ${(nearest / 1000).toFixed(3)} m`;
    }

    const status = $("status");
    status.textContent = f.status;
    status.className = `badge ${f.status}`;
    $("sim-time").textContent = formatSeconds(f.sim_time_s);
    $("wall-time").textContent = formatSeconds((performance.now() - this.wallStart) / 1000);
    $("steps").textContent = String(f.steps);
    $("controller-name").textContent = controllerLabel(f.controller);
    $("inputs").textContent = String(f.inputs);
    $("end-reason").textContent = endReasonLabel(f.end_reason, f.end_detail);

    const total = f.network_length_m;
    $("progress").textContent = `${fmt(f.progress_m)} / ${fmt(total)} m`;
    $("progress-bar").style.width = `${Math.max(0, Math.min(1, f.progress_m / total)) * 100}%`;
    $("distance").textContent = `${fmt(f.distance_m)} m`;
    $("reward").textContent = fmt(f.reward, 4);
    this.drawRewards();
    this.drawTimeline(f.sim_time_s);

    f.joints.forEach((angle, i) => {
      const row = this.joints[i];
      if (!row) return;
      row.m.set(positionAction(row.actuator.range_rad, angle));
      row.cells[0].textContent = `${((angle * 180) / Math.PI).toFixed(1)}°`;
      row.cells[1].textContent = fmt(f.joint_speeds[i]);
      const mode = f.modes[6 + i];
      row.tag.className = `mode ${mode === "position" ? "position" : "velocity"}`;
      row.tag.textContent = mode === "position" ? "pos" : "vel";
    });
    f.wheel_speeds.forEach((speed, i) => {
      const row = this.wheels[i];
      if (!row) return;
      row.m.set(speed / row.actuator.max_speed_rad_s);
      row.cells[0].textContent = fmt(speed);
      row.cells[1].textContent = fmt(f.wheel_forces_n[i], 1);
      const on = f.wheel_forces_n[i] > this.contactN;
      row.tag.className = `contact${on ? " on" : ""}`;
      row.tag.title = on ? "on the wall" : "free";
    });
    const tag = (label, on) => {
      const span = document.createElement("span");
      span.className = `clamp-tag${on ? " on" : ""}`;
      span.textContent = `${label} ${on ? "clamped" : "free"}`;
      return span;
    };
    $("clamp-state").replaceChildren(tag("front", f.clamped[0]), tag("rear", f.clamped[1]));
  }

  /** Shows the action last sent (`sent`) or, when this viewer sends none, the last one applied. */
  showCommand(action, group = []) {
    action.forEach((v, i) => {
      const c = this.commands[i];
      if (!c) return;
      c.m.set(v);
      c.value.textContent = v.toFixed(2);
      c.label.style.color = group.includes(i) ? "var(--text)" : "";
    });
  }

  recordSkill(f) {
    const skill = f.skill;
    const last = this.timeline[this.timeline.length - 1];
    if (!last || last.skill !== skill) {
      if (last) last.t1 = f.sim_time_s;
      this.timeline.push({ skill, t0: f.sim_time_s, t1: f.sim_time_s });
      if (skill) {
        const li = document.createElement("li");
        const b = document.createElement("b");
        b.className = `skill-${skill}`;
        b.textContent = skill;
        li.append(b, ` at ${formatSeconds(f.sim_time_s)}, ${fmt(f.progress_m)} m`);
        $("skill-log").prepend(li);
      }
      const chip = $("skill");
      chip.textContent = skill || "—";
      chip.style.background = skill ? SKILL_COLORS[skill] : "";
      chip.style.color = skill ? "#0e1117" : "";
    } else {
      last.t1 = f.sim_time_s;
    }
  }

  drawTimeline(now) {
    const canvas = $("timeline");
    const { w, h } = sizeCanvas(canvas);
    const ctx = canvas.getContext("2d");
    ctx.clearRect(0, 0, w, h);
    const span = Math.max(now, 1);
    for (const seg of this.timeline) {
      if (!seg.skill) continue;
      ctx.fillStyle = SKILL_COLORS[seg.skill] || "#888";
      const x0 = (seg.t0 / span) * w;
      const x1 = Math.max((seg.t1 / span) * w, x0 + 1);
      ctx.fillRect(x0, 0, x1 - x0, h);
    }
  }

  drawRewards() {
    const canvas = $("reward-plot");
    const { w, h, ratio } = sizeCanvas(canvas);
    const ctx = canvas.getContext("2d");
    ctx.clearRect(0, 0, w, h);
    const r = this.rewards;
    if (r.length < 2) return;
    const lo = Math.min(0, ...r);
    const hi = Math.max(1e-6, ...r);
    const y = (v) => h - 2 - ((v - lo) / (hi - lo)) * (h - 4);
    ctx.strokeStyle = "#2a3342";
    ctx.beginPath();
    ctx.moveTo(0, y(0));
    ctx.lineTo(w, y(0));
    ctx.stroke();
    ctx.strokeStyle = "#36d6b4";
    ctx.lineWidth = 1.5 * ratio;
    ctx.beginPath();
    r.forEach((v, i) => {
      const x = (i / (r.length - 1)) * w;
      if (i === 0) ctx.moveTo(x, y(v));
      else ctx.lineTo(x, y(v));
    });
    ctx.stroke();
  }

  /** Adds a line to the event log; `bad` marks failures. */
  logEvent(title, detail, bad = false) {
    const li = document.createElement("li");
    if (bad) li.className = "bad";
    const b = document.createElement("b");
    b.textContent = title;
    li.append(b, document.createTextNode(` ${detail} · ${new Date().toLocaleTimeString()}`));
    const log = $("events");
    log.prepend(li);
    while (log.children.length > 50) log.lastElementChild.remove();
  }
}
