// The session this page is attached to, and the one place its state lives in the browser: the
// session's info, its WebSocket, this page's role (`drive` or `watch`) and the latest frame.
// Attaching (from a start, the session list or the page's #session= hash) and leaving; the
// scene and frames to the 3D view and the panels; the server's events; the session card's
// buttons (pause/resume, step, reset, take or release control, leave, end, the live speed),
// End and Leave asking first while this page drives a study episode; the badges at the top,
// the study mode's hidden view and the HUD.

import { api, showError, toast } from "./api.js";
import { confirmDialog } from "./dialogs.js";
import { $ } from "./dom.js";
import { formatSeconds } from "./panels.js";
import { SessionSocket } from "./session.js";
import { endReasonLabel } from "./vocab.js";

/** How often the panels and controls follow the frames (Hz). */
const UI_HZ = 10;

export class CurrentSession {
  /**
   * Shows the attached session through `display` (a Display: the 3D view, the panels and the
   * plots, live as a sliding window). `hooks` may have
   * `attached()`, `detached()`, `changed()` (after attaching, leaving or ending a session),
   * `scene(msg)`, `event(msg)`, `episodeEnded(msg)` and `restarted()` (a new episode after an
   * ended one).
   */
  constructor(display, hooks = {}) {
    this.display = display;
    this.panels = display.panels;
    this.hooks = hooks;
    /** The session's info (`SessionInfo`), or null when none is attached. */
    this.info = null;
    /** The session's WebSocket, or null when it is closed. */
    this.socket = null;
    /** `drive` (takes control on connecting) or `watch` (read-only). */
    this.role = null;
    /** The latest frame, or null before the first. */
    this.frame = null;
    this.drawn = null;
    this.wire();
    setInterval(() => this.follow(), 1000 / UI_HZ);
  }

  hook(name, arg) {
    if (this.hooks[name]) this.hooks[name](arg);
  }

  /** Whether this page holds control. */
  get inControl() {
    return !!(this.socket && this.socket.inControl);
  }

  /** Whether this page sends the actions: in control of a human-driven session. */
  drivesActions() {
    return this.inControl && !!this.info && this.info.controller.kind === "human";
  }

  /** Whether this page chooses the skills: in control as a hierarchical agent's master. */
  takesSkills() {
    return this.inControl && !!this.info && this.info.controller.kind === "human_master";
  }

  /** Connects to a session, as its driver (`drive`: takes control) or read-only (`watch`). */
  attach(info, role) {
    if (this.socket) this.detach();
    this.info = info;
    this.role = role;
    this.frame = null;
    this.display.reset();
    this.hook("attached");
    const socket = new SessionSocket(info.id)
      .on("scene", (m) => this.onScene(m))
      .on("frame", (f) => this.onFrame(f))
      .on("episode_ended", (m) => this.onEpisodeEnded(m))
      .on("event", (m) => this.onEvent(m))
      .on("error", (m) => {
        showError(new Error(m.message), `Server refused (${m.code})`);
        this.panels.logEvent("error", `${m.code}: ${m.message}`, true);
      })
      .on("closed", (reason) => {
        if (this.socket !== socket) return;
        toast(`Connection to ${info.id} closed: ${reason}`, "error");
        this.panels.logEvent("closed", reason, true);
        this.socket = null;
        this.render();
      });
    this.socket = socket;
    socket.opened
      .then(() => {
        if (role === "drive") socket.takeControl();
      })
      .catch((e) => showError(e));
    history.replaceState(null, "", `#session=${encodeURIComponent(info.id)}&role=${role}`);
    $("live-speed").value = String(info.speed);
    this.render();
    this.hook("changed");
  }

  /** Leaves the session (releasing control first); it keeps running on the server. */
  detach() {
    if (this.socket) {
      if (this.socket.inControl) this.socket.releaseControl();
      this.socket.close();
    }
    this.socket = null;
    this.info = null;
    this.role = null;
    this.frame = null;
    this.display.reset();
    document.body.classList.remove("study");
    history.replaceState(null, "", location.pathname + location.search);
    this.hook("detached");
    this.render();
    this.hook("changed");
  }

  /** Attaches to the session named by the page's `#session=ID&role=R`, if another one. */
  async resumeFromHash() {
    const params = new URLSearchParams(location.hash.slice(1));
    const id = params.get("session");
    if (!id || (this.info && this.info.id === id)) return;
    try {
      const info = await api.session(id);
      this.attach(info, params.get("role") === "drive" ? "drive" : "watch");
    } catch (e) {
      showError(e, "Cannot open the session");
      history.replaceState(null, "", location.pathname + location.search);
    }
  }

  onScene(scene) {
    this.display.scene(scene, this.info ? this.info.mode : "free");
    this.hook("scene", scene);
    this.panels.logEvent("scene", `${scene.scenario} seed ${scene.seed}, ${scene.network_length_m.toFixed(2)} m`);
  }

  onFrame(f) {
    const previous = this.frame;
    this.frame = f;
    this.display.frame(f);
    this.display.plots.push(f);
    if (this.info) this.info.status = f.status;
    if (previous && previous.status === "ended" && f.status !== "ended") this.hook("restarted");
  }

  onEvent(m) {
    const bad = m.event === "session_error" || m.event === "control_denied";
    this.panels.logEvent(m.event.replace(/_/g, " "), m.detail, bad);
    if (m.event === "control_denied") toast(m.detail, "error", "Control denied");
    this.hook("event", m);
    if (m.event === "session_ended" || m.event === "session_error") {
      toast(m.detail, m.event === "session_error" ? "error" : "info", "Session over");
      const s = this.socket;
      this.socket = null;
      if (s) s.close();
    }
    this.render();
  }

  /** The episode ended: logged with how far it got and why, then handed to the page. */
  onEpisodeEnded(m) {
    const why = endReasonLabel(m.reason, m.detail);
    this.panels.logEvent("episode ended", `${why}: ${m.distance_m.toFixed(2)} of ${m.network_length_m.toFixed(2)} m in ${m.steps} steps`);
    this.hook("episodeEnded", m);
    this.render();
  }

  /** The panels and controls follow the frames a few times a second: enough to read, and cheap. */
  follow() {
    const f = this.frame;
    if (!f || f === this.drawn) return;
    this.drawn = f;
    const speed = this.info ? this.info.speed : 1;
    this.display.draw(f, !this.drivesActions(), `${formatSeconds(f.sim_time_s)} · ${speed}× · frame ${f.seq}`);
    this.display.plots.redraw();
    this.renderControls();
  }

  /** Sends `name` (`pause`, `resume`, `step`, `reset`) to the session. */
  async command(name) {
    const info = this.info;
    if (!info) return;
    try {
      const after = await api.command(info.id, name);
      if (this.info === info) {
        info.status = after.status;
        this.renderControls();
      }
    } catch (e) {
      showError(e, `Cannot ${name}`);
    }
  }

  /** Pauses a running session, resumes a paused one. */
  togglePause() {
    if (!this.frame) return;
    this.command(this.frame.status === "paused" ? "resume" : "pause");
  }

  /** Whether this page drives a study episode that has not ended (End and Leave ask first). */
  inStudyEpisode() {
    const status = this.frame ? this.frame.status : this.info ? this.info.status : null;
    return !!(this.info && this.info.mode === "study" && this.role === "drive" && status && status !== "ended");
  }

  /**
   * Whether to go on: true outside a running study episode, else whether the operator
   * confirms `dialog` (see `confirmDialog`) while this page stays on the same session.
   */
  async confirmInStudy(dialog) {
    const info = this.info;
    if (!this.inStudyEpisode()) return true;
    return (await confirmDialog(dialog)) && this.info === info;
  }

  /** Leaves the session; in a running study episode only after the operator confirms. */
  async leave() {
    if (!this.info) return;
    const ok = await this.confirmInStudy({
      title: "Leave the study trial?",
      text: "The session keeps running on the server without you: the robot's wheels stop, and the episode is recorded when it ends (or as aborted when the session is ended).",
      confirm: "Leave",
    });
    if (ok) this.detach();
  }

  /**
   * Deletes the session on the server (its trials and recording stay). In a running study
   * episode only after the operator confirms: the server records the episode as aborted.
   */
  async end() {
    const info = this.info;
    if (!info) return;
    const ok = await this.confirmInStudy({
      title: "End the study trial?",
      text: "The episode so far is recorded as an aborted trial, with its recording, and the session ends.",
      confirm: "End and record as aborted",
    });
    if (!ok) return;
    const socket = this.socket;
    if (socket) socket.expectClose();
    try {
      await api.remove(info.id);
      toast(`Session ${info.id} ended; its trials and recording stay on the results page.`, "good");
      if (this.info === info) this.detach();
    } catch (e) {
      if (socket) socket.expectClose(false);
      showError(e, "Cannot end the session");
    }
    this.hook("changed");
  }

  toggleControl() {
    const s = this.socket;
    if (!s) return;
    if (s.inControl) s.releaseControl();
    else s.takeControl();
    this.render();
  }

  setSpeed(factor) {
    if (this.inControl && this.socket.speed(factor) && this.info) {
      this.info.speed = factor;
      this.panels.logEvent("speed", `${factor}×`);
    }
  }

  wire() {
    $("pause").addEventListener("click", () => this.togglePause());
    $("step").addEventListener("click", () => this.command("step"));
    $("reset").addEventListener("click", () => this.command("reset"));
    $("leave").addEventListener("click", () => this.leave());
    $("end").addEventListener("click", () => this.end());
    $("control-btn").addEventListener("click", () => this.toggleControl());
    $("live-speed").addEventListener("change", () => this.setSpeed(Number($("live-speed").value)));
  }

  /** The badges, the session card and the study layout for the attached session. */
  render() {
    const info = this.info;
    const connected = !!(this.socket && info);
    const conn = $("conn");
    conn.textContent = connected ? `live · ${info.scenario}` : info ? "disconnected" : "no session";
    conn.className = `badge ${connected ? "ok" : info ? "warn" : ""}`;
    const role = $("role");
    const inControl = connected && this.socket.inControl;
    role.textContent = inControl ? "in control" : "watching (read-only)";
    role.className = `badge ${inControl ? "ok" : ""}${connected ? "" : " hidden"}`;
    $("session-id").textContent = info ? info.id : "";
    document.body.classList.toggle("study", !!(info && info.mode === "study" && this.role === "drive"));
    $("study-operator").textContent = info && info.operator ? info.operator : "";
    $("skill-buttons").classList.toggle("hidden", !(info && info.controller.kind === "human_master"));
    $("placeholder").classList.toggle("hidden", connected);
    this.renderControls();
  }

  /** The session card's buttons and the skill buttons, for the status and who holds control. */
  renderControls() {
    const connected = !!(this.socket && this.info);
    const inControl = connected && this.socket.inControl;
    const status = this.frame ? this.frame.status : this.info ? this.info.status : null;
    $("pause").disabled = !inControl || status === "ended";
    $("pause").textContent = status === "paused" ? "Resume" : "Pause";
    $("step").disabled = !inControl || status === "ended";
    $("reset").disabled = !inControl;
    $("live-speed").disabled = !inControl;
    $("end").disabled = !inControl;
    $("leave").disabled = !this.info;
    const ctl = $("control-btn");
    ctl.disabled = !connected;
    ctl.textContent = inControl ? "Release control" : "Take control";
    const skill = this.frame ? this.frame.skill : null;
    for (const b of $("skills").children) {
      b.disabled = !this.takesSkills();
      b.classList.toggle("on", b.dataset.skill === skill);
    }
  }
}
