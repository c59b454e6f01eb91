// After each episode: the box over the view with the trial the server recorded for it (the
// study's result for a study trial), with "Next episode" for the driver and a link to the
// results page; Close or Esc hides it.

import { api, showError } from "./api.js";
import { onEscape } from "./dialogs.js";
import { $, button, escapeHtml } from "./dom.js";
import { endReasonLabel } from "./vocab.js";

export class TrialBox {
  /** The box for the episodes of `current` (a CurrentSession). */
  constructor(current) {
    this.current = current;
    onEscape(() => {
      if ($("trial-result").classList.contains("hidden")) return false;
      this.hide();
      return true;
    });
  }

  /** Hides the box. */
  hide() {
    $("trial-result").classList.add("hidden");
  }

  /** Shows that the episode ended (`ended`: the server's `episode_ended`) and its trial. */
  async show(ended) {
    const current = this.current;
    const info = current.info;
    if (!info) return;
    const box = $("trial-result");
    const why = endReasonLabel(ended.reason, ended.detail);
    const summary = `${ended.distance_m.toFixed(2)} of ${ended.network_length_m.toFixed(2)} m in ${ended.steps} steps`;
    box.innerHTML = `<h3>Episode over: ${escapeHtml(why)}</h3><div class="dim">${summary}.</div>`;
    box.classList.remove("hidden");
    let trial = null;
    if (ended.trial_id !== null) {
      try {
        [trial = null] = await api.trials({ id: ended.trial_id });
      } catch (e) {
        showError(e, "Cannot read the trial");
        return;
      }
    }
    if (current.info !== info) return;
    const lines = trial
      ? `Recorded as trial <b>#${trial.id}</b>${trial.operator ? ` for <b>${escapeHtml(trial.operator)}</b>` : ""}:
         ${trial.success ? '<span class="success">reached the end</span>' : '<span class="failure">did not reach the end</span>'},
         ${trial.distance_m.toFixed(2)} m, ${trial.sim_s.toFixed(1)} s simulated, ${trial.inputs} inputs.`
      : "The server has not recorded a trial for this episode.";
    box.innerHTML = `<h3>Episode over: ${escapeHtml(why)}</h3><div>${lines}</div>`;
    box.dataset.trial = trial ? String(trial.id) : "";
    const row = document.createElement("div");
    row.className = "button-row";
    if (current.role === "drive") row.append(button("Next episode", () => current.command("reset")));
    const results = button("Results", () => (location.href = "results.html"));
    row.append(results, button("Close", () => this.hide(), "Esc"));
    box.append(row);
  }
}
