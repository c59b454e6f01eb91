// Driving aids that keep the study's fairness rule (in study mode the operator sees only the
// depth image and the robot's own sensors): in every mode the steps and time left and a
// "stuck" hint read from the robot's own sensors (wheels commanded but the encoders show no
// turning, or a wheel pressing hard on the wall); in free mode only, a mini-map of the network
// with the robot's position and the next bend's direction and distance.

import { $ } from "./dom.js";
import { formatSeconds } from "./panels.js";

/** Frames the stuck hint looks back over (1.5 s at 20 Hz). */
const STUCK_FRAMES = 30;
/** Mean commanded wheel action above which the wheels count as driven. */
const DRIVEN = 0.3;
/** Encoder speed below this share of the commanded speed counts as not turning. */
const NOT_TURNING = 0.15;
/** A wheel pressing on the wall harder than this (N) counts as wedged. */
const WEDGED_N = 80;

const BEND_NAMES = { 0: "up", 90: "left", 180: "down", 270: "right" };

/** The bend direction `deg` (0 up, 90 left, 180 down, 270 right) in words. */
function direction(deg) {
  const d = ((Math.round(deg) % 360) + 360) % 360;
  return BEND_NAMES[d] || `${d}°`;
}

export class DrivingAids {
  constructor() {
    this.scene = null;
    this.history = [];
    this.free = false;
  }

  /** Forgets the session. */
  reset() {
    this.scene = null;
    this.history = [];
    $("remaining").textContent = "—";
    $("stuck").classList.add("hidden");
    $("minimap-card").classList.add("hidden");
  }

  /** The session's scene and mode: the mini-map is shown in free mode only. */
  setScene(scene, mode) {
    this.scene = scene;
    this.history = [];
    this.free = mode === "free";
    $("minimap-card").classList.toggle("hidden", !this.free);
    const pts = scene.centerline;
    // The map looks along the axis the network extends least in.
    const span = [0, 1, 2].map((k) => Math.max(...pts.map((p) => p[k])) - Math.min(...pts.map((p) => p[k])));
    const drop = span.indexOf(Math.min(...span));
    this.axes = [0, 1, 2].filter((k) => k !== drop);
  }

  /** Takes each frame (for the stuck hint's history). */
  update(f) {
    this.history.push(f);
    if (this.history.length > STUCK_FRAMES) this.history.shift();
  }

  /** Draws the aids for the latest frame `f` (a few times a second). */
  render(f) {
    const sc = this.scene;
    if (!sc || !f) return;
    const left = Math.max(0, sc.max_steps - f.steps);
    $("remaining").textContent = `${left} steps · ${formatSeconds(left * sc.control_dt_s)}`;
    const hint = this.stuck();
    $("stuck").textContent = hint || "";
    $("stuck").classList.toggle("hidden", !hint || f.status === "ended");
    if (this.free) this.drawMap(f);
  }

  /** Why the robot looks stuck by its own sensors, or null. */
  stuck() {
    const h = this.history;
    if (h.length < STUCK_FRAMES) return null;
    const mean = (xs) => xs.reduce((a, b) => a + b, 0) / xs.length;
    const commanded = mean(h.map((f) => mean(f.action.slice(0, 6).map(Math.abs))));
    const maxSpeed = this.scene.actuators[0].max_speed_rad_s;
    const turning = mean(h.map((f) => mean(f.wheel_speeds.map(Math.abs))));
    if (commanded > DRIVEN && turning < NOT_TURNING * commanded * maxSpeed) {
      return "Stuck? The wheels are driven but the encoders show them barely turning: clamp, or change the posture.";
    }
    const force = Math.max(...h[h.length - 1].wheel_forces_n);
    if (force > WEDGED_N) return `Stuck? A wheel presses ${force.toFixed(0)} N on the wall: the robot may be wedged; open a V.`;
    return null;
  }

  /** The mini-map: the centerline seen along its flattest axis, the end point, the robot and the next bend. */
  drawMap(f) {
    const canvas = $("minimap");
    const box = canvas.getBoundingClientRect();
    const ratio = devicePixelRatio || 1;
    const w = Math.max(1, Math.round(box.width * ratio));
    const h = Math.max(1, Math.round(box.height * ratio));
    if (canvas.width !== w || canvas.height !== h) {
      canvas.width = w;
      canvas.height = h;
    }
    const [a, b] = this.axes;
    const pts = this.scene.centerline;
    const xs = pts.map((p) => p[a]);
    const ys = pts.map((p) => p[b]);
    const [x0, x1, y0, y1] = [Math.min(...xs), Math.max(...xs), Math.min(...ys), Math.max(...ys)];
    const pad = 8 * ratio;
    const scale = Math.min((w - 2 * pad) / Math.max(x1 - x0, 1e-3), (h - 2 * pad) / Math.max(y1 - y0, 1e-3));
    const px = (p) => [pad + (p[a] - x0) * scale, h - pad - (p[b] - y0) * scale];
    const ctx = canvas.getContext("2d");
    ctx.clearRect(0, 0, w, h);
    ctx.strokeStyle = "#4a5568";
    ctx.lineWidth = 3 * ratio;
    ctx.beginPath();
    pts.forEach((p, i) => (i ? ctx.lineTo(...px(p)) : ctx.moveTo(...px(p))));
    ctx.stroke();
    const dot = (p, color, r) => {
      ctx.fillStyle = color;
      ctx.beginPath();
      ctx.arc(...px(p), r * ratio, 0, Math.PI * 2);
      ctx.fill();
    };
    dot(this.scene.end_point, "#ff6bd6", 4);
    dot(f.links[0].p, "#36d6b4", 4);
    const next = this.scene.segments.find((s) => s.kind === "bend" && s.start_s + s.length_m > f.progress_m);
    $("next-bend").textContent = next
      ? `next bend: ${direction(next.direction_deg)}, ${Math.max(0, next.start_s - f.progress_m).toFixed(2)} m ahead`
      : "no bend ahead";
  }
}
