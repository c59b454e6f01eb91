// The time-series plots (uPlot, vendored): joint angles, joint speeds, wheel speeds, wall
// forces, and reward with progress (hidden in study mode, as the progress card is), each over simulated time with the skill timeline as a
// band along its top. Live they show a sliding window of the latest frames; in a replay the
// whole episode (the server's series) with a line at the frame shown.
//
// The values are in the server's series columns (`GET /api/replays/{id}/series`), and live
// frames are turned into the same columns by `seriesRow`.

import uPlot from "uplot";

/** The series columns, as the server names them (server/PROTOCOL.md, `ReplaySeries`). */
const COLUMNS = ["sim_time_s", "progress_m", "reward"];
for (const name of ["joint", "joint_speed", "wheel_speed", "wheel_force"]) {
  for (let i = 1; i <= 6; i++) COLUMNS.push(`${name}_${i}`);
}
COLUMNS.push("skill");

/** The skills in the order the `skill` column numbers them from 1. */
const SKILLS = ["clamp-drive", "enter-turn", "exit-turn"];
const SKILL_COLORS = { "clamp-drive": "#4fb3ff", "enter-turn": "#f2b84b", "exit-turn": "#c792ea" };
const LINE_COLORS = ["#ff6b6b", "#f2b84b", "#36d6b4", "#4fb3ff", "#c792ea", "#e0e0e0"];

/** Frames the live plots keep: 30 s at 20 control steps a second. */
const WINDOW = 600;

/** The plots: a title, the columns drawn, the labels, and whether the second series has its own axis. */
const CHARTS = [
  { id: "joints", title: "Joint angles (rad)", prefix: "joint_", label: "J" },
  { id: "joint-speeds", title: "Joint speeds (rad/s)", prefix: "joint_speed_", label: "J" },
  { id: "wheel-speeds", title: "Wheel speeds (rad/s)", prefix: "wheel_speed_", label: "w" },
  { id: "forces", title: "Wall forces (N)", prefix: "wheel_force_", label: "w" },
  { id: "reward", title: "Reward and progress (m)", columns: ["reward", "progress_m"], labels: ["reward", "progress"], twoAxes: true },
];

/** The columns and labels a chart draws. */
function chartColumns(chart) {
  if (chart.columns) return { columns: chart.columns, labels: chart.labels };
  const columns = [1, 2, 3, 4, 5, 6].map((i) => `${chart.prefix}${i}`);
  return { columns, labels: [1, 2, 3, 4, 5, 6].map((i) => `${chart.label}${i}`) };
}

/** A live frame as a series row (the server's columns). */
export function seriesRow(f) {
  const skill = f.skill ? SKILLS.indexOf(f.skill) + 1 : 0;
  return [f.sim_time_s, f.progress_m, f.reward, ...f.joints, ...f.joint_speeds, ...f.wheel_speeds, ...f.wheel_forces_n, skill];
}

/** The runs of one skill in `time` and `skill` columns: `{skill, t0, t1}`. */
function skillRuns(time, skill) {
  const runs = [];
  for (let i = 0; i < time.length; i++) {
    const s = skill[i];
    const last = runs[runs.length - 1];
    if (last && last.code === s) last.t1 = time[i];
    else runs.push({ code: s, skill: SKILLS[s - 1], t0: time[i], t1: time[i] });
  }
  return runs.filter((r) => r.skill);
}

export class Plots {
  /** The plots in the element `box`. */
  constructor(box) {
    this.box = box;
    this.columns = COLUMNS.map(() => []);
    this.cursor = null;
    this.charts = CHARTS.map((chart) => this.build(chart));
    new ResizeObserver(() => this.resize()).observe(box);
  }

  build(chart) {
    const holder = document.createElement("div");
    holder.className = "plot-holder";
    holder.dataset.plot = chart.id;
    holder.dataset.points = "0";
    const title = document.createElement("div");
    title.className = "label";
    title.textContent = chart.title;
    holder.append(title);
    this.box.append(holder);
    const { columns, labels } = chartColumns(chart);
    const series = [{ label: "t (s)" }];
    labels.forEach((label, i) => {
      series.push({ label, stroke: LINE_COLORS[i % LINE_COLORS.length], width: 1.25, scale: chart.twoAxes && i === 1 ? "right" : "y", points: { show: false } });
    });
    const axis = { stroke: "#8a93a6", grid: { stroke: "#232a36", width: 1 }, ticks: { stroke: "#2a3342", width: 1 }, size: 36, font: "10px sans-serif" };
    const axes = [{ ...axis, size: 24 }, { ...axis, scale: "y", size: 44 }];
    if (chart.twoAxes) axes.push({ ...axis, scale: "right", side: 1, grid: { show: false } });
    const opts = {
      width: this.width(),
      height: 110,
      legend: { show: true, live: false },
      cursor: { show: false },
      scales: chart.twoAxes ? { x: { time: false }, y: {}, right: {} } : { x: { time: false }, y: {} },
      series,
      axes,
      hooks: { draw: [(u) => this.decorate(u)] },
    };
    const plot = new uPlot(opts, [[], ...columns.map(() => [])], holder);
    return { chart, columns: columns.map((c) => COLUMNS.indexOf(c)), holder, plot };
  }

  width() {
    return Math.max(160, Math.floor(this.box.clientWidth || 280));
  }

  resize() {
    const w = this.width();
    for (const c of this.charts) if (c.plot.width !== w) c.plot.setSize({ width: w, height: 110 });
  }

  /** Draws the skill band along the top of the plot area and the replay's cursor line. */
  decorate(u) {
    const ctx = u.ctx;
    const { left, top, width, height } = u.bbox;
    const time = this.columns[0];
    const band = Math.round(5 * devicePixelRatio);
    ctx.save();
    for (const run of skillRuns(time, this.columns[COLUMNS.length - 1])) {
      const x0 = u.valToPos(run.t0, "x", true);
      const x1 = Math.max(u.valToPos(run.t1, "x", true), x0 + 1);
      ctx.fillStyle = SKILL_COLORS[run.skill];
      ctx.fillRect(Math.max(left, x0), top, Math.min(left + width, x1) - Math.max(left, x0), band);
    }
    if (this.cursor !== null) {
      const x = u.valToPos(this.cursor, "x", true);
      ctx.strokeStyle = "#ffffff";
      ctx.lineWidth = devicePixelRatio;
      ctx.beginPath();
      ctx.moveTo(x, top);
      ctx.lineTo(x, top + height);
      ctx.stroke();
    }
    ctx.restore();
  }

  /** Forgets the values (a new session, episode or replay). */
  reset() {
    this.columns = COLUMNS.map(() => []);
    this.cursor = null;
    this.redraw();
  }

  /** Adds a live frame to the sliding window (drawn at the next `redraw`). */
  push(f) {
    const time = this.columns[0];
    if (time.length && f.sim_time_s < time[time.length - 1] - 1e-6) this.columns = COLUMNS.map(() => []);
    seriesRow(f).forEach((v, i) => this.columns[i].push(v));
    if (this.columns[0].length > WINDOW) for (const c of this.columns) c.splice(0, c.length - WINDOW);
  }

  /** Shows a whole episode: the server's `ReplaySeries`. */
  showSeries(series) {
    this.columns = COLUMNS.map((name) => {
      const i = series.columns.indexOf(name);
      return i < 0 ? [] : series.values[i];
    });
    this.redraw();
  }

  /** Marks simulated time `t` (the replay's frame) on every plot. */
  setCursor(t) {
    this.cursor = t;
    for (const c of this.charts) c.plot.redraw(false, false);
  }

  /** Draws the current values. */
  redraw() {
    for (const c of this.charts) {
      c.plot.setData([this.columns[0], ...c.columns.map((i) => this.columns[i])]);
      c.holder.dataset.points = String(this.columns[0].length);
    }
  }
}
