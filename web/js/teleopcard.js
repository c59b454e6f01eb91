// The Teleoperation card and the operator's inputs: the group, wheel-set, posture-preset and skill buttons,
// skill choices (buttons, keys, gamepad) for a human master, and the loop that sends the
// operator's action 20 times a second while this page drives a human session.

import { toast } from "./api.js";
import { $, button } from "./dom.js";
import { GROUPS, SKILLS, WHEEL_SETS } from "./teleop.js";

/** How often the action is sent (Hz). */
const SEND_HZ = 20;

export class TeleopCard {
  /** The card for `teleop` (Teleop) driving `current` (CurrentSession), showing commands in `panels`. */
  constructor(teleop, current, panels) {
    this.teleop = teleop;
    this.current = current;
    this.panels = panels;
    this.sentTimes = [];
    $("groups").replaceChildren(
      ...GROUPS.map((g, i) => button(g.label, () => teleop.selectGroup(i), `key ${g.key}`)),
    );
    $("wheelsets").replaceChildren(
      ...WHEEL_SETS.map((w, i) => button(w.label, () => teleop.selectWheelSet(i), "Q cycles")),
    );
    $("skills").replaceChildren(
      ...SKILLS.map((s) => {
        const b = button(s.label, () => this.chooseSkill(s.id), `key ${s.key}`);
        b.dataset.skill = s.id;
        return b;
      }),
    );
    $("presets").replaceChildren(
      button("Straighten Vs", () => teleop.setPreset("straighten"), "open both Vs to straight (a joint key cancels)"),
      button("Clamp Vs", () => teleop.setPreset("clamp"), "close each V until its wheels are on the wall (a joint key cancels)"),
    );
    this.render();
    this.sendLoop();
  }

  /** Marks the selected group and wheel set. */
  render() {
    [...$("groups").children].forEach((b, i) => b.classList.toggle("on", i === this.teleop.group));
    [...$("wheelsets").children].forEach((b, i) => b.classList.toggle("on", i === this.teleop.wheelSet));
  }

  /** Sends the skill `id`, when this page is the master in control. */
  chooseSkill(id) {
    const current = this.current;
    if (!current.info || current.info.controller.kind !== "human_master") return;
    if (!current.takesSkills()) {
      toast("Take control to choose the skill.", "error");
      return;
    }
    current.socket.skill(id);
    this.panels.logEvent("skill sent", id);
  }

  sendLoop() {
    let last = performance.now();
    setInterval(() => {
      const now = performance.now();
      const dt = Math.min((now - last) / 1000, 0.2);
      last = now;
      this.send(now, dt);
    }, 1000 / SEND_HZ);
  }

  send(now, dt) {
    const current = this.current;
    const teleop = this.teleop;
    const pads = navigator.getGamepads ? Array.from(navigator.getGamepads()).filter(Boolean) : [];
    $("gamepad").textContent = pads.length ? pads[0].id.slice(0, 28) : "no gamepad";
    if (!current.drivesActions()) {
      if (current.takesSkills()) teleop.pad();
      const agent = current.info && current.info.controller.kind !== "human";
      $("sent-rate").textContent = !current.socket ? "" : agent ? "(applied by the agent)" : "(last applied)";
      return;
    }
    const action = teleop.compute(current.frame, dt);
    if (!action) return;
    if (current.socket.action(action)) {
      this.sentTimes.push(now);
      while (this.sentTimes.length && this.sentTimes[0] < now - 1000) this.sentTimes.shift();
    }
    this.panels.showCommand(action, GROUPS[teleop.group].joints.concat(WHEEL_SETS[teleop.wheelSet].wheels));
    $("sent-rate").textContent = `${this.sentTimes.length}/s`;
  }
}
