// A finished episode's replay (the page's `#replay=ID`): its info, scene and whole-episode
// series first, then its frames in chunks as the timeline reaches them (a few chunks kept).
// The Replay card's timeline plays and pauses, changes speed, scrubs, steps frame by frame and
// jumps to the previous or next skill switch or event; each frame shown goes through the same
// Display as a live one, and the plots show the whole episode with a line at that frame.

import { api, replayFrames, showError } from "./api.js";
import { $, button } from "./dom.js";
import { formatSeconds } from "./panels.js";
import { controllerLabel, endReasonLabel } from "./vocab.js";

/** Frames fetched at once. */
const CHUNK = 200;
/** Chunks kept in memory. */
const KEEP = 12;
/** Rows of the whole-episode plots. */
const SERIES_POINTS = 2000;

export class ReplayPlayer {
  /** Replays into `display` (a Display); `hooks` may have `opened(info)` and `closed()`. */
  constructor(display, hooks = {}) {
    this.display = display;
    this.hooks = hooks;
    /** The replay's `ReplayInfo`, or null when none is open. */
    this.info = null;
    this.index = 0;
    this.playing = false;
    this.speed = 1;
    this.chunks = new Map();
    this.wire();
  }

  /** Opens replay `id` at its first frame; resolves once that frame is shown. */
  async open(id) {
    this.close(false);
    const started = performance.now();
    try {
      const [info, scene, series] = await Promise.all([api.replay(id), api.replayScene(id), api.replaySeries(id, SERIES_POINTS)]);
      this.info = info;
      this.controlDt = scene.control_dt_s || 0.05;
      document.body.classList.add("replaying");
      this.display.reset();
      this.display.scene(scene, info.mode);
      this.display.plots.showSeries(series);
      this.renderCard();
      await this.seek(0);
      this.openedMs = performance.now() - started;
      $("replay-card").dataset.openedMs = this.openedMs.toFixed(0);
      if (this.hooks.opened) this.hooks.opened(info);
    } catch (e) {
      showError(e, "Cannot open the replay");
      this.close();
    }
  }

  /** Closes the replay (and the page's `#replay=` with `clearHash`). */
  close(clearHash = true) {
    if (!this.info) return;
    this.pause();
    this.info = null;
    this.chunks.clear();
    document.body.classList.remove("replaying");
    this.display.reset();
    $("placeholder").classList.remove("hidden");
    if (clearHash) history.replaceState(null, "", location.pathname + location.search);
    if (this.hooks.closed) this.hooks.closed();
  }

  /** The frames of chunk `k`, fetched once and kept among the latest few. */
  chunk(k) {
    let c = this.chunks.get(k);
    if (!c) {
      c = replayFrames(this.info.id, k * CHUNK, Math.min(CHUNK, this.info.frames - k * CHUNK));
      this.chunks.set(k, c);
      c.catch(() => this.chunks.delete(k));
      while (this.chunks.size > KEEP) this.chunks.delete(this.chunks.keys().next().value);
    } else {
      this.chunks.delete(k);
      this.chunks.set(k, c);
    }
    return c;
  }

  /** Frame `i` (a stored frame message). */
  async frameAt(i) {
    const k = Math.floor(i / CHUNK);
    const frames = await this.chunk(k);
    if (k + 1 < Math.ceil(this.info.frames / CHUNK) && i % CHUNK > CHUNK / 2) this.chunk(k + 1);
    return frames[i - k * CHUNK];
  }

  /** Shows frame `i` (clamped to the episode). */
  async seek(i) {
    const info = this.info;
    if (!info) return;
    const index = Math.max(0, Math.min(info.frames - 1, Math.round(i)));
    this.target = index;
    const f = await this.frameAt(index);
    if (this.info !== info || this.target !== index) return;
    this.index = index;
    this.frame = f;
    this.display.frame(f);
    this.display.draw(f, true, `replay · ${formatSeconds(f.sim_time_s)} · ${this.speed}× · frame ${index + 1} of ${info.frames}`);
    this.display.plots.setCursor(f.sim_time_s);
    $("replay-scrub").value = String(index);
    $("replay-pos").textContent = `frame ${index + 1} / ${info.frames} · ${formatSeconds(f.sim_time_s)} · step ${f.steps}`;
    $("replay-card").dataset.frame = String(index);
  }

  /** Moves `n` frames (negative: back) and pauses. */
  step(n) {
    this.pause();
    this.seek(this.index + n);
  }

  /** Jumps to the next (`dir` 1) or previous (`dir` -1) mark of `kind` (`skill`, or any). */
  jump(dir, kind = null) {
    if (!this.info) return;
    const marks = this.info.marks.filter((m) => !kind || m.kind === kind);
    const target = dir > 0 ? marks.find((m) => m.frame > this.index) : marks.reverse().find((m) => m.frame < this.index);
    if (target) {
      this.pause();
      this.seek(target.frame);
    }
  }

  play() {
    if (!this.info || this.playing) return;
    if (this.index >= this.info.frames - 1) this.seek(0);
    this.playing = true;
    this.clock = { wall: performance.now(), index: this.index };
    $("replay-play").textContent = "Pause";
    const tick = () => {
      if (!this.playing) return;
      const elapsed = (performance.now() - this.clock.wall) / 1000;
      const next = Math.min(this.info.frames - 1, this.clock.index + Math.floor((elapsed * this.speed) / this.controlDt));
      if (next !== this.index && next !== this.target) this.seek(next);
      if (next >= this.info.frames - 1) this.pause();
      else this.timer = setTimeout(tick, 50);
    };
    tick();
  }

  pause() {
    this.playing = false;
    clearTimeout(this.timer);
    $("replay-play").textContent = "Play";
  }

  setSpeed(factor) {
    this.speed = factor;
    if (this.playing) this.clock = { wall: performance.now(), index: this.index };
  }

  wire() {
    $("replay-play").addEventListener("click", () => (this.playing ? this.pause() : this.play()));
    $("replay-back").addEventListener("click", () => this.step(-1));
    $("replay-fwd").addEventListener("click", () => this.step(1));
    $("replay-prev-skill").addEventListener("click", () => this.jump(-1, "skill"));
    $("replay-next-skill").addEventListener("click", () => this.jump(1, "skill"));
    $("replay-prev-mark").addEventListener("click", () => this.jump(-1));
    $("replay-next-mark").addEventListener("click", () => this.jump(1));
    $("replay-speed").addEventListener("change", () => this.setSpeed(Number($("replay-speed").value)));
    $("replay-scrub").addEventListener("input", () => {
      this.pause();
      this.seek(Number($("replay-scrub").value));
    });
    $("replay-close").addEventListener("click", () => this.close());
  }

  /** The Replay card for the open replay: what the episode was, its marks, its recording. */
  renderCard() {
    const info = this.info;
    $("replay-id").textContent = info.id;
    $("replay-what").textContent = `${info.scenario} seed ${info.seed} · ${controllerLabel(info.controller)} · ${info.mode}${info.operator ? ` · ${info.operator}` : ""} · ${endReasonLabel(info.end_reason, info.end_detail)}, ${info.distance_m.toFixed(2)} m in ${info.steps} steps`;
    const scrub = $("replay-scrub");
    scrub.max = String(Math.max(0, info.frames - 1));
    scrub.value = "0";
    $("replay-rrd").href = info.recording;
    $("replay-rrd").download = `${info.id}.rrd`;
    $("replay-marks").replaceChildren(
      ...info.marks.map((m) => {
        const li = document.createElement("li");
        li.className = `mark-${m.kind}`;
        li.dataset.frame = String(m.frame);
        const b = button(m.text, () => {
          this.pause();
          this.seek(m.frame);
        });
        if (m.kind === "skill") b.className = `skill-${m.text}`;
        li.append(b, ` ${formatSeconds(m.sim_time_s)}`);
        return li;
      }),
    );
  }
}
