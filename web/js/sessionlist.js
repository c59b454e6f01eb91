// The running sessions in the left column, each to watch read-only (or, when its episode
// ended, replay), drive, or download its rerun recording; the attached one is marked.

import { api, showError } from "./api.js";
import { $, button, escapeHtml } from "./dom.js";
import { controllerLabel } from "./vocab.js";

/** How often the list is fetched again (ms). */
const REFRESH_MS = 3000;

export class SessionList {
  /** The list, attaching through `current` (a CurrentSession); refreshes itself. */
  constructor(current) {
    this.current = current;
    $("refresh-sessions").addEventListener("click", () => this.refresh());
    setInterval(() => this.refresh(), REFRESH_MS);
  }

  /** Fetches the sessions and redraws the list. */
  async refresh() {
    let list;
    try {
      list = await api.sessions();
    } catch (e) {
      showError(e, "Cannot list the sessions");
      return;
    }
    const box = $("sessions");
    if (list.length === 0) {
      box.innerHTML = '<p class="hint">None yet.</p>';
      return;
    }
    const currentId = this.current.info ? this.current.info.id : null;
    box.replaceChildren(
      ...list
        .slice()
        .reverse()
        .map((s) => this.item(s, s.id === currentId)),
    );
  }

  item(s, isCurrent) {
    const el = document.createElement("div");
    el.className = `session-item${isCurrent ? " current" : ""}`;
    const who = controllerLabel(s.controller);
    el.innerHTML = `<div class="top"><b class="mono">${escapeHtml(s.id)}</b><span class="badge ${escapeHtml(s.status)}">${escapeHtml(s.status)}</span></div>
      <div class="dim">${escapeHtml(s.scenario)} · ${escapeHtml(who)} · ${escapeHtml(s.mode)}${s.operator ? ` · ${escapeHtml(s.operator)}` : ""}</div>
      <div class="dim">${s.progress_m.toFixed(2)} m · episode ${s.episodes} · ${s.viewers} viewer${s.viewers === 1 ? "" : "s"}</div>`;
    const buttons = document.createElement("div");
    buttons.className = "buttons";
    // An ended episode is replayed rather than watched frozen; Drive can still reset it.
    const ended = s.status === "ended" && s.replay;
    buttons.append(
      ended
        ? button("Replay", () => (location.hash = `replay=${encodeURIComponent(s.replay)}`), "replay the finished episode")
        : button("Watch", () => this.current.attach(s, "watch"), "read-only"),
      button("Drive", () => this.current.attach(s, "drive"), "take control"),
      button("Recording", () => (location.href = `/api/sessions/${encodeURIComponent(s.id)}/recording.rrd`), "download the rerun recording of the latest episode"),
    );
    el.append(buttons);
    return el;
  }
}
