// The "New session" form: the scenario and controller lists (human, every agent, and human
// as master over each hierarchical agent's skills), their descriptions, the seed, free or
// study mode with the operator's name, the speed, a preview of the scenario's pipe, and
// starting the session.

import { api, showError, toast } from "./api.js";
import { $ } from "./dom.js";
import { controllerLabel } from "./vocab.js";

/** The scenario chosen when the page opens, if the server has it. */
const PREFERRED_SCENARIO = "eval-5-junction";

function option(value, text, title = "") {
  const o = document.createElement("option");
  o.value = value;
  o.textContent = text;
  if (title) o.title = title;
  return o;
}

/** The controller list's groups: each agent `group` of `GET /api/agents`, in this order. */
const GROUPS = [
  ["built_in", "Built-in agents"],
  ["hierarchical", "Learned hierarchical agents"],
  ["flat", "Learned flat agents"],
  ["skill", "Learned skills (under the scripted master)"],
];

/** An `<optgroup>` labelled `label` holding `options`. */
function group(label, options) {
  const g = document.createElement("optgroup");
  g.label = label;
  g.append(...options);
  return g;
}

export class NewSessionForm {
  /**
   * The form; `started(info)` gets each session it starts, `preview(scene)` the scene of the
   * chosen scenario when "Preview" is pressed.
   */
  constructor(started, preview) {
    this.started = started;
    this.preview = preview;
    this.scenarios = [];
    this.agents = [];
    for (const id of ["scenario", "controller", "mode"]) $(id).addEventListener("change", () => this.describe());
    $("start").addEventListener("click", () => this.start());
    $("preview").addEventListener("click", () => this.showPreview());
  }

  /** Loads the scenarios and agents into the lists. */
  async load() {
    try {
      const [scenarios, agents] = await Promise.all([api.scenarios(), api.agents()]);
      this.scenarios = scenarios;
      this.agents = agents;
    } catch (e) {
      showError(e, "Cannot load scenarios and agents");
      return;
    }
    const sel = $("scenario");
    sel.replaceChildren(...this.scenarios.map((s) => option(s.name, `${s.name} · ${s.summary}`)));
    if (this.scenarios.some((s) => s.name === PREFERRED_SCENARIO)) sel.value = PREFERRED_SCENARIO;
    const groups = [group("Human", [option("human", "Human · keyboard / gamepad")])];
    for (const [id, label] of GROUPS) {
      const members = this.agents.filter((a) => a.group === id);
      if (members.length) {
        groups.push(group(label, members.map((a) => option(`agent:${a.name}`, `Agent · ${a.name}`, a.description))));
      }
    }
    const masters = this.agents.filter((x) => x.hierarchical);
    if (masters.length) {
      groups.push(
        group(
          "Human as master",
          masters.map((a) => option(`master:${a.name}`, `Human as master · ${a.name}'s skills`, a.description)),
        ),
      );
    }
    $("controller").replaceChildren(...groups);
    this.describe();
  }

  /** Describes the chosen scenario and controller; shows the study fields in study mode. */
  describe() {
    const sc = this.scenarios.find((s) => s.name === $("scenario").value);
    $("scenario-desc").textContent = sc ? `${sc.description} (${sc.kind})` : "";
    const dynamic = sc && sc.kind === "dynamic";
    $("seed-note").textContent = dynamic ? "(picks the network; blank: random)" : "(blank: the server picks)";
    const [kind, name] = $("controller").value.split(":");
    const agent = this.agents.find((a) => a.name === name);
    $("controller-desc").textContent =
      kind === "human"
        ? "You drive all twelve actuators."
        : kind === "master"
          ? `You pick the skills; ${name}'s skill policies drive.`
          : agent
            ? agent.description
            : "";
    const study = $("mode").value === "study";
    // An agent drives alone: its session has no operator (the server refuses one).
    $("operator-row").classList.toggle("hidden", !study || kind === "agent");
    $("study-note").classList.toggle("hidden", !study);
  }

  /** Fetches the chosen scenario's scene (with the form's seed) for the preview. */
  async showPreview() {
    const seed = $("seed").value.trim();
    try {
      this.preview(await api.scenarioScene($("scenario").value, seed === "" ? 0 : Number(seed)));
    } catch (e) {
      showError(e, "Cannot preview the scenario");
    }
  }

  /** Starts a session from the form (a study trial needs the operator's name). */
  async start() {
    const [kind, name] = $("controller").value.split(":");
    const body = {
      scenario: $("scenario").value,
      controller: kind === "human" ? "human" : name,
      human_master: kind === "master",
      mode: $("mode").value,
      speed: Number($("speed").value),
    };
    const seed = $("seed").value.trim();
    if (seed !== "") body.seed = Number(seed);
    const operator = kind === "agent" ? "" : $("operator").value.trim();
    if (operator) body.operator = operator;
    if (body.mode === "study" && kind !== "agent" && !operator) {
      toast("A study trial needs the operator's name.", "error", "Study");
      $("operator").focus();
      return;
    }
    $("start").disabled = true;
    try {
      const info = await api.create(body);
      const master = info.controller.kind === "human_master" ? " (you are the master)" : "";
      toast(`${info.scenario}, ${controllerLabel(info.controller)}${master}`, "good", `Session ${info.id}`);
      this.started(info);
    } catch (e) {
      showError(e, "Cannot start the session");
    } finally {
      $("start").disabled = false;
    }
  }
}
