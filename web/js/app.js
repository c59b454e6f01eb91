// The drive-and-watch page's entry: builds the 3D view, the panels, the operator's inputs and
// the page's parts, wires them together and attaches to the session in the page's hash.
// Each part lives in its own module:
//
//   current.js      the attached session (its one state), the session card and its buttons
//   newsession.js   the New session form: scenarios, controllers, study mode, start
//   sessionlist.js  the running sessions to watch, drive or download
//   teleopcard.js   the Teleoperation card, skill choices, sending the action at 20 Hz
//   study.js        the trial recorded after each episode
//   help.js         the key help dialog
//   dialogs.js      the in-page confirmation and Esc closing the open dialog
//   viewcontrols.js the camera and pipe-look buttons
//   aids.js         driving aids: steps left, the stuck hint, the free mode's mini-map
//   display.js      the one path from scenes and frames to the view, panels and plots
//   plots.js        the time-series plots (uPlot)
//   replay.js       a finished episode's replay (#replay=ID) and its timeline
//
// Below 1024 px the side panels sit under the 3D view behind two tabs, switched here.

import { $ } from "./dom.js";
import { CurrentSession } from "./current.js";
import { setupHelp, toggleHelp } from "./help.js";
import { NewSessionForm } from "./newsession.js";
import { DrivingAids } from "./aids.js";
import { Display } from "./display.js";
import { Panels } from "./panels.js";
import { Plots } from "./plots.js";
import { ReplayPlayer } from "./replay.js";
import { View3D } from "./scene3d.js";
import { SessionList } from "./sessionlist.js";
import { TrialBox } from "./study.js";
import { Teleop } from "./teleop.js";
import { TeleopCard } from "./teleopcard.js";
import { ViewControls } from "./viewcontrols.js";

const view = new View3D($("view3d"));
const panels = new Panels();
const display = new Display(view, panels, new Plots($("plots")), new DrivingAids());
const viewControls = new ViewControls(view);

/** What a key or gamepad command does (teleop.js names them). */
function keyCommand(name) {
  const driving = current.inControl;
  if (name === "toggle-pause" && driving) current.togglePause();
  else if (name === "step" && driving) current.command("step");
  else if (name === "reset" && driving) current.command("reset");
  else if (name.startsWith("cam-")) viewControls.setCamera(name.slice(4));
  else if (name === "pipe-look") viewControls.cycleLook();
  else if (name === "help") toggleHelp();
}

const teleop = new Teleop({
  change: () => card.render(),
  skill: (id) => card.chooseSkill(id),
  command: keyCommand,
});
const current = new CurrentSession(display, {
  attached: () => {
    replay.close(false);
    teleop.unprime();
    trials.hide();
  },
  detached: () => trials.hide(),
  changed: () => sessions.refresh(),
  scene: (scene) => teleop.setScene(scene),
  restarted: () => {
    trials.hide();
    teleop.unprime();
  },
  event: (m) => {
    if (m.event === "control_granted") teleop.unprime();
  },
  episodeEnded: (m) => trials.show(m),
});
const replay = new ReplayPlayer(display, { opened: () => sessions.refresh() });
const trials = new TrialBox(current);
const sessions = new SessionList(current);
const card = new TeleopCard(teleop, current, panels);
const form = new NewSessionForm(
  (info) => current.attach(info, "drive"),
  (scene) => {
    // A preview only takes an empty view: never a session's or a replay's.
    if (current.info || replay.info) return;
    display.reset();
    display.scene(scene, "free");
    $("hud").textContent = `preview · ${scene.scenario} seed ${scene.seed} · ${scene.network_length_m.toFixed(2)} m`;
  },
);

/** Shows the side panel of the tab `button` (narrow layouts), marking the tab. */
function showTab(button) {
  document.body.classList.toggle("tab-right", button.dataset.tab === "right");
  for (const b of $("panel-tabs").children) b.classList.toggle("on", b === button);
}
for (const b of $("panel-tabs").children) b.addEventListener("click", () => showTab(b));

setupHelp();
current.render();
await form.load();
await sessions.refresh();
/** Opens what the page's hash names: `#replay=ID`, else the session of `#session=ID`. */
async function followHash() {
  const id = new URLSearchParams(location.hash.slice(1)).get("replay");
  if (id) {
    if (replay.info && replay.info.id === id) return;
    if (current.info) current.detach();
    history.replaceState(null, "", `#replay=${encodeURIComponent(id)}`);
    await replay.open(id);
  } else {
    await current.resumeFromHash();
  }
}

await followHash();
window.addEventListener("hashchange", () => followHash());
