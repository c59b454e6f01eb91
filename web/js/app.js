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
//
// Below 1024 px the side panels sit under the 3D view behind two tabs, switched here.

import { $ } from "./dom.js";
import { CurrentSession } from "./current.js";
import { setupHelp, toggleHelp } from "./help.js";
import { NewSessionForm } from "./newsession.js";
import { Panels } from "./panels.js";
import { View3D } from "./scene3d.js";
import { SessionList } from "./sessionlist.js";
import { TrialBox } from "./study.js";
import { Teleop } from "./teleop.js";
import { TeleopCard } from "./teleopcard.js";
import { ViewControls } from "./viewcontrols.js";

const view = new View3D($("view3d"));
const panels = new Panels();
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
const current = new CurrentSession(view, panels, {
  attached: () => {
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
const trials = new TrialBox(current);
const sessions = new SessionList(current);
const card = new TeleopCard(teleop, current, panels);
const form = new NewSessionForm((info) => current.attach(info, "drive"));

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
await current.resumeFromHash();
window.addEventListener("hashchange", () => current.resumeFromHash());
