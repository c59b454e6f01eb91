// The drive-and-watch page: session control, the WebSocket session, teleoperation at 20 Hz,
// study mode, and the wiring between the 3D view and the panels.

import { api, showError, toast } from "./api.js";
import { SessionSocket } from "./session.js";
import { View3D } from "./scene3d.js";
import { Panels, formatSeconds } from "./panels.js";
import { GROUPS, KEY_HELP, PAD_HELP, SKILLS, Teleop, WHEEL_SETS } from "./teleop.js";

const SEND_HZ = 20;
const UI_HZ = 10;
const $ = (id) => document.getElementById(id);

const state = {
  info: null,
  socket: null,
  role: null,
  frame: null,
  scenarios: [],
  agents: [],
  sentTimes: [],
  shownTrials: new Set(),
};

const view = new View3D($("view3d"));
const panels = new Panels();
const teleop = new Teleop({
  change: () => renderTeleop(),
  skill: (id) => chooseSkill(id),
  command: (name) => keyCommand(name),
});

function button(label, onClick, title = "") {
  const b = document.createElement("button");
  b.textContent = label;
  if (title) b.title = title;
  b.addEventListener("click", onClick);
  return b;
}

function setupTeleop() {
  $("groups").replaceChildren(
    ...GROUPS.map((g, i) => button(g.label, () => teleop.selectGroup(i), `key ${g.key}`)),
  );
  $("wheelsets").replaceChildren(
    ...WHEEL_SETS.map((w, i) => button(w.label, () => teleop.selectWheelSet(i), "Q cycles")),
  );
  $("skills").replaceChildren(
    ...SKILLS.map((s) => {
      const b = button(s.label, () => chooseSkill(s.id), `key ${s.key}`);
      b.dataset.skill = s.id;
      return b;
    }),
  );
  const rows = (table, title, entries) => {
    table.innerHTML = `<tr><th colspan="2">${title}</th></tr>`;
    for (const [keys, what] of entries) {
      const tr = document.createElement("tr");
      const k = document.createElement("td");
      k.innerHTML = keys
        .split(" ")
        .map((part) => (part === "/" || part.startsWith("(") ? part : `<kbd>${part}</kbd>`))
        .join(" ");
      const w = document.createElement("td");
      w.textContent = what;
      tr.append(k, w);
      table.append(tr);
    }
  };
  rows($("help-keys"), "Keyboard", KEY_HELP);
  rows($("help-pad"), "Gamepad", PAD_HELP);
  renderTeleop();
}

function renderTeleop() {
  [...$("groups").children].forEach((b, i) => b.classList.toggle("on", i === teleop.group));
  [...$("wheelsets").children].forEach((b, i) => b.classList.toggle("on", i === teleop.wheelSet));
}

function toggleHelp(show) {
  $("help").classList.toggle("hidden", !show);
}

async function loadCatalogue() {
  try {
    const [scenarios, agents] = await Promise.all([api.scenarios(), api.agents()]);
    state.scenarios = scenarios;
    state.agents = agents;
  } catch (e) {
    showError(e, "Cannot load scenarios and agents");
    return;
  }
  const sel = $("scenario");
  sel.replaceChildren(
    ...state.scenarios.map((s) => {
      const o = document.createElement("option");
      o.value = s.name;
      o.textContent = `${s.name} · ${s.summary}`;
      return o;
    }),
  );
  const preferred = state.scenarios.find((s) => s.name === "eval-5-junction");
  if (preferred) sel.value = preferred.name;
  const ctl = $("controller");
  const options = [{ value: "human", text: "Human · keyboard / gamepad" }];
  for (const a of state.agents) options.push({ value: `agent:${a.name}`, text: `Agent · ${a.name}` });
  for (const a of state.agents.filter((x) => x.hierarchical)) {
    options.push({ value: `master:${a.name}`, text: `Human as master · ${a.name}'s skills` });
  }
  ctl.replaceChildren(
    ...options.map(({ value, text }) => {
      const o = document.createElement("option");
      o.value = value;
      o.textContent = text;
      return o;
    }),
  );
  describeChoice();
}

function describeChoice() {
  const sc = state.scenarios.find((s) => s.name === $("scenario").value);
  $("scenario-desc").textContent = sc ? `${sc.description} (${sc.kind})` : "";
  const dynamic = sc && sc.kind === "dynamic";
  $("seed-note").textContent = dynamic ? "(picks the network; blank: random)" : "(blank: the server picks)";
  const [kind, name] = $("controller").value.split(":");
  const agent = state.agents.find((a) => a.name === name);
  $("controller-desc").textContent =
    kind === "human"
      ? "You drive all twelve actuators."
      : kind === "master"
        ? `You pick the skills; ${name}'s skill policies drive.`
        : agent
          ? agent.description
          : "";
  const study = $("mode").value === "study";
  $("operator-row").classList.toggle("hidden", !study);
  $("study-note").classList.toggle("hidden", !study);
}

async function startSession() {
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
  const operator = $("operator").value.trim();
  if (operator) body.operator = operator;
  if (body.mode === "study" && !operator) {
    toast("A study trial needs the operator's name.", "error", "Study");
    $("operator").focus();
    return;
  }
  $("start").disabled = true;
  try {
    const info = await api.create(body);
    toast(`${info.scenario}, ${info.controller}${info.human_master ? " (you are the master)" : ""}`, "good", `Session ${info.id}`);
    attach(info, "drive");
  } catch (e) {
    showError(e, "Cannot start the session");
  } finally {
    $("start").disabled = false;
  }
}

function detach() {
  if (state.socket) {
    if (state.socket.inControl) state.socket.releaseControl();
    state.socket.close();
  }
  state.socket = null;
  state.info = null;
  state.role = null;
  state.frame = null;
  panels.reset();
  document.body.classList.remove("study");
  $("trial-result").classList.add("hidden");
  history.replaceState(null, "", location.pathname + location.search);
  renderSession();
  refreshSessions();
}

/** Connects to a session, as its driver (`drive`: takes control) or read-only (`watch`). */
function attach(info, role) {
  if (state.socket) detach();
  state.info = info;
  state.role = role;
  state.frame = null;
  teleop.unprime();
  panels.reset();
  $("trial-result").classList.add("hidden");
  const socket = new SessionSocket(info.id, {
    scene: onScene,
    frame: onFrame,
    event: onEvent,
    error: (m) => {
      showError(new Error(m.message), `Server refused (${m.code})`);
      panels.logEvent("error", `${m.code}: ${m.message}`, true);
    },
    closed: (reason) => {
      if (state.socket !== socket) return;
      toast(`Connection to ${info.id} closed: ${reason}`, "error");
      panels.logEvent("closed", reason, true);
      state.socket = null;
      renderSession();
    },
  });
  state.socket = socket;
  socket.opened
    .then(() => {
      if (role === "drive") socket.takeControl();
    })
    .catch((e) => showError(e));
  history.replaceState(null, "", `#session=${encodeURIComponent(info.id)}&role=${role}`);
  $("live-speed").value = String(info.speed);
  renderSession();
  refreshSessions();
}

function onScene(scene) {
  view.setScene(scene);
  panels.setScene(scene);
  $("placeholder").classList.add("hidden");
  panels.logEvent("scene", `${scene.scenario} seed ${scene.seed}, ${scene.network_length_m.toFixed(2)} m`);
}

function onFrame(f) {
  const previous = state.frame;
  state.frame = f;
  view.setFrame(f);
  panels.update(f);
  if (state.info) state.info.status = f.status;
  if (previous && previous.status === "ended" && f.status !== "ended") {
    $("trial-result").classList.add("hidden");
    teleop.unprime();
  }
}

/** The panels and controls follow the frames a few times a second: enough to read, and cheap. */
function uiLoop() {
  setInterval(() => {
    const f = state.frame;
    if (!f || f === state.drawn) return;
    state.drawn = f;
    panels.render();
    if (!drivesActions()) panels.showCommand(f.action);
    const speed = state.info ? state.info.speed : 1;
    $("hud").textContent = `${formatSeconds(f.sim_time_s)} · ${speed}× · frame ${f.seq}`;
    renderControls();
  }, 1000 / UI_HZ);
}

function onEvent(m) {
  const bad = m.event === "session_error" || m.event === "control_denied";
  panels.logEvent(m.event.replace(/_/g, " "), m.detail, bad);
  if (m.event === "control_granted") teleop.unprime();
  if (m.event === "control_denied") toast(m.detail, "error", "Control denied");
  if (m.event === "episode_ended") showTrial(m.detail);
  if (m.event === "session_ended" || m.event === "session_error") {
    toast(m.detail, m.event === "session_error" ? "error" : "info", "Session over");
    const s = state.socket;
    state.socket = null;
    if (s) s.close();
  }
  renderSession();
}

/** After an episode: the trial the server recorded for it. */
async function showTrial(detail) {
  const info = state.info;
  if (!info) return;
  const box = $("trial-result");
  const f = state.frame;
  const summary = f ? `${f.distance_m.toFixed(2)} m in ${formatSeconds(f.sim_time_s)}` : "";
  box.innerHTML = `<h3>Episode over: ${escapeHtml(detail)}</h3><div class="dim">${summary}. Looking up the recorded trial…</div>`;
  box.classList.remove("hidden");
  let trial = null;
  for (let i = 0; i < 20 && !trial; i++) {
    try {
      const list = await api.trials({ scenario: info.scenario, limit: 20 });
      trial = list.find((t) => t.session_id === info.id && !state.shownTrials.has(t.id)) || null;
    } catch (e) {
      showError(e, "Cannot read the trials");
      return;
    }
    if (!trial) await new Promise((r) => setTimeout(r, 250));
  }
  if (state.info !== info) return;
  if (trial) state.shownTrials.add(trial.id);
  const lines = trial
    ? `Recorded as trial <b>#${trial.id}</b>${trial.operator ? ` for <b>${escapeHtml(trial.operator)}</b>` : ""}:
       ${trial.success ? '<span class="success">reached the end</span>' : '<span class="failure">did not reach the end</span>'},
       ${trial.distance_m.toFixed(2)} m, ${trial.sim_s.toFixed(1)} s simulated, ${trial.inputs} inputs.`
    : "The server has not recorded a trial for this episode.";
  box.innerHTML = `<h3>Episode over: ${escapeHtml(detail)}</h3><div>${lines}</div>`;
  box.dataset.trial = trial ? String(trial.id) : "";
  const row = document.createElement("div");
  row.className = "button-row";
  if (state.role === "drive") row.append(button("Next episode", () => command("reset")));
  const results = button("Results", () => (location.href = "results.html"));
  row.append(results, button("Close", () => box.classList.add("hidden")));
  box.append(row);
}

function escapeHtml(s) {
  return String(s).replace(/[&<>"']/g, (c) => `&#${c.charCodeAt(0)};`);
}

function drivesActions() {
  return !!(state.socket && state.socket.inControl && state.info && state.info.controller === "human");
}

function takesSkills() {
  return !!(state.socket && state.socket.inControl && state.info && state.info.human_master);
}

function chooseSkill(id) {
  if (!state.info || !state.info.human_master) return;
  if (!takesSkills()) {
    toast("Take control to choose the skill.", "error");
    return;
  }
  state.socket.skill(id);
  panels.logEvent("skill sent", id);
}

async function command(name) {
  const info = state.info;
  if (!info) return;
  try {
    const after = await api.command(info.id, name);
    if (state.info === info) {
      info.status = after.status;
      renderControls();
    }
  } catch (e) {
    showError(e, `Cannot ${name}`);
  }
}

function togglePause() {
  if (!state.frame) return;
  command(state.frame.status === "paused" ? "resume" : "pause");
}

function keyCommand(name) {
  const driving = state.socket && state.socket.inControl;
  if (name === "toggle-pause" && driving) togglePause();
  else if (name === "step" && driving) command("step");
  else if (name === "reset" && driving) command("reset");
  else if (name.startsWith("cam-")) setCamera(name.slice(4));
  else if (name === "pipe-look") {
    const looks = ["glass", "cutaway", "opaque"];
    setLook(looks[(looks.indexOf(view.look) + 1) % looks.length]);
  } else if (name === "help") toggleHelp($("help").classList.contains("hidden"));
}

function setCamera(mode) {
  view.setCamera(mode);
  for (const b of $("cameras").children) b.classList.toggle("on", b.dataset.cam === mode);
}

function setLook(look) {
  view.setLook(look);
  for (const b of $("pipe-looks").children) b.classList.toggle("on", b.dataset.look === look);
}

function renderSession() {
  const info = state.info;
  const connected = !!(state.socket && info);
  const conn = $("conn");
  conn.textContent = connected ? `live · ${info.scenario}` : info ? "disconnected" : "no session";
  conn.className = `badge ${connected ? "ok" : info ? "warn" : ""}`;
  const role = $("role");
  const inControl = connected && state.socket.inControl;
  role.textContent = inControl ? "in control" : "watching (read-only)";
  role.className = `badge ${inControl ? "ok" : ""}${connected ? "" : " hidden"}`;
  $("session-id").textContent = info ? info.id : "";
  document.body.classList.toggle("study", !!(info && info.mode === "study" && state.role === "drive"));
  $("study-operator").textContent = info && info.operator ? info.operator : "";
  $("skill-buttons").classList.toggle("hidden", !(info && info.human_master));
  $("placeholder").classList.toggle("hidden", connected);
  renderControls();
}

function renderControls() {
  const connected = !!(state.socket && state.info);
  const inControl = connected && state.socket.inControl;
  const status = state.frame ? state.frame.status : state.info ? state.info.status : null;
  $("pause").disabled = !inControl || status === "ended";
  $("pause").textContent = status === "paused" ? "Resume" : "Pause";
  $("step").disabled = !inControl || status === "ended";
  $("reset").disabled = !inControl;
  $("live-speed").disabled = !inControl;
  $("end").disabled = !inControl;
  $("leave").disabled = !state.info;
  const ctl = $("control-btn");
  ctl.disabled = !connected;
  ctl.textContent = inControl ? "Release control" : "Take control";
  for (const b of $("skills").children) b.disabled = !takesSkills();
  const skill = state.frame ? state.frame.skill : null;
  for (const b of $("skills").children) b.classList.toggle("on", b.dataset.skill === skill);
}

async function refreshSessions() {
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
  box.replaceChildren(
    ...list
      .slice()
      .reverse()
      .map((s) => {
        const el = document.createElement("div");
        el.className = `session-item${state.info && state.info.id === s.id ? " current" : ""}`;
        const who = s.human_master ? `human master · ${s.controller}` : s.controller;
        el.innerHTML = `<div class="top"><b class="mono">${escapeHtml(s.id)}</b><span class="badge ${escapeHtml(s.status)}">${escapeHtml(s.status)}</span></div>
          <div class="dim">${escapeHtml(s.scenario)} · ${escapeHtml(who)} · ${escapeHtml(s.mode)}${s.operator ? ` · ${escapeHtml(s.operator)}` : ""}</div>
          <div class="dim">${s.progress_m.toFixed(2)} m · episode ${s.episodes} · ${s.viewers} viewer${s.viewers === 1 ? "" : "s"}</div>`;
        const buttons = document.createElement("div");
        buttons.className = "buttons";
        buttons.append(
          button("Watch", () => attach(s, "watch"), "read-only"),
          button("Drive", () => attach(s, "drive"), "take control"),
          button("Recording", () => (location.href = `/api/sessions/${encodeURIComponent(s.id)}/recording.rrd`), "download the rerun recording"),
        );
        el.append(buttons);
        return el;
      }),
  );
}

function sendLoop() {
  let last = performance.now();
  setInterval(() => {
    const now = performance.now();
    const dt = Math.min((now - last) / 1000, 0.2);
    last = now;
    const pads = navigator.getGamepads ? Array.from(navigator.getGamepads()).filter(Boolean) : [];
    $("gamepad").textContent = pads.length ? pads[0].id.slice(0, 28) : "no gamepad";
    if (!drivesActions()) {
      if (takesSkills()) teleop.pad();
      const agent = state.info && state.info.controller !== "human";
      $("sent-rate").textContent = !state.socket ? "" : agent ? "(applied by the agent)" : "(last applied)";
      return;
    }
    const action = teleop.compute(state.frame, dt);
    if (state.socket.action(action)) {
      state.sentTimes.push(now);
      while (state.sentTimes.length && state.sentTimes[0] < now - 1000) state.sentTimes.shift();
    }
    panels.showCommand(action, GROUPS[teleop.group].joints.concat(WHEEL_SETS[teleop.wheelSet].wheels));
    $("sent-rate").textContent = `${state.sentTimes.length}/s`;
  }, 1000 / SEND_HZ);
}

function wire() {
  $("scenario").addEventListener("change", describeChoice);
  $("controller").addEventListener("change", describeChoice);
  $("mode").addEventListener("change", describeChoice);
  $("start").addEventListener("click", startSession);
  $("pause").addEventListener("click", togglePause);
  $("step").addEventListener("click", () => command("step"));
  $("reset").addEventListener("click", () => command("reset"));
  $("leave").addEventListener("click", detach);
  $("end").addEventListener("click", async () => {
    const info = state.info;
    if (!info) return;
    if (state.socket) state.socket.closedByUs = true;
    try {
      await api.remove(info.id);
      toast(`Session ${info.id} ended; its trials and recording stay on the results page.`, "good");
      if (state.info === info) detach();
    } catch (e) {
      if (state.socket) state.socket.closedByUs = false;
      showError(e, "Cannot end the session");
    }
    refreshSessions();
  });
  $("control-btn").addEventListener("click", () => {
    const s = state.socket;
    if (!s) return;
    if (s.inControl) s.releaseControl();
    else s.takeControl();
    renderSession();
  });
  $("live-speed").addEventListener("change", () => {
    const factor = Number($("live-speed").value);
    if (state.socket && state.socket.inControl && state.socket.speed(factor) && state.info) {
      state.info.speed = factor;
      panels.logEvent("speed", `${factor}×`);
    }
  });
  $("refresh-sessions").addEventListener("click", refreshSessions);
  $("help-btn").addEventListener("click", () => toggleHelp(true));
  $("help-close").addEventListener("click", () => toggleHelp(false));
  $("help").addEventListener("click", (e) => {
    if (e.target === $("help")) toggleHelp(false);
  });
  for (const b of $("cameras").children) b.addEventListener("click", () => setCamera(b.dataset.cam));
  for (const b of $("pipe-looks").children) b.addEventListener("click", () => setLook(b.dataset.look));
}

async function resumeFromHash() {
  const params = new URLSearchParams(location.hash.slice(1));
  const id = params.get("session");
  if (!id || (state.info && state.info.id === id)) return;
  try {
    const info = await api.session(id);
    attach(info, params.get("role") === "drive" ? "drive" : "watch");
  } catch (e) {
    showError(e, "Cannot open the session");
    history.replaceState(null, "", location.pathname + location.search);
  }
}

setupTeleop();
wire();
renderSession();
sendLoop();
uiLoop();
setInterval(refreshSessions, 3000);
await loadCatalogue();
await refreshSessions();
await resumeFromHash();
window.addEventListener("hashchange", resumeFromHash);
