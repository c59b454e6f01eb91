// Keyboard and gamepad to the 12-D action (w1..w6, J1..J6; docs/observation.md).
//
// The wheels take one drive value (all six, or the front or rear three). The arrow keys and
// the right stick drive the selected actuator group: a V (both joints together to close or
// open it, the difference to bend it), J3 or the camera joint J6. A joint in velocity mode
// gets the stick as its speed; a joint in position mode keeps a set-point that the stick
// moves, so it holds where it was steered to. The joints' ranges come from the session's scene
// (server/PROTOCOL.md): no action is computed before it.

export const GROUPS = [
  { id: "front", label: "Front V", joints: [6, 7], key: "1" },
  { id: "rear", label: "Rear V", joints: [10, 9], key: "2" },
  { id: "j3", label: "J3", joints: [8], key: "3" },
  { id: "camera", label: "Camera", joints: [11], key: "4" },
];

export const WHEEL_SETS = [
  { id: "all", label: "All wheels", wheels: [0, 1, 2, 3, 4, 5] },
  { id: "front", label: "Front", wheels: [0, 1, 2] },
  { id: "rear", label: "Rear", wheels: [3, 4, 5] },
];

export const SKILLS = [
  { id: "clamp-drive", label: "Clamp Drive", key: "Z", button: 0 },
  { id: "enter-turn", label: "Enter Turn", key: "X", button: 1 },
  { id: "exit-turn", label: "Exit Turn", key: "C", button: 2 },
];

/** What each key does, for the help. */
export const KEY_HELP = [
  ["W / S", "wheels forward / back (the selected wheel set)"],
  ["Q", "wheel set: all → front → rear"],
  ["1 2 3 4", "arrow keys drive: front V (J1 J2), rear V (J4 J5), J3, camera J6"],
  ["↑ / ↓", "selected V: close / open both joints, stopping at clamped and at straight; J3, J6: turn + / −"],
  ["← / →", "selected V: bend (outer joint against inner); J3, J6: turn − / +"],
  ["Shift", "fine: a third of the speed"],
  ["Space (hold)", "brake: wheels and joint speeds 0"],
  ["Z X C", "skill Clamp Drive, Enter Turn, Exit Turn (human as master)"],
  ["P / N / R", "pause or resume / one step / reset"],
  ["F O V", "camera: follow, orbit, nose"],
  ["T", "pipe: glass → cut-away → opaque"],
  ["H", "this help"],
];

/** What each gamepad control does (standard mapping), for the help. */
export const PAD_HELP = [
  ["left\u00a0stick\u00a0↕", "wheels forward / back"],
  ["right\u00a0stick\u00a0↕↔", "the selected group, as ↑↓ and ←→"],
  ["LB / RB", "previous / next group"],
  ["D-pad\u00a0←→", "wheel set"],
  ["A B X", "skill Clamp Drive, Enter Turn, Exit Turn"],
  ["Y (hold)", "brake"],
  ["Start", "pause / resume"],
];

const DEAD_ZONE = 0.15;
const FINE = 0.35;
/** How fast a position set-point moves at full stick, in normalized units per second. */
const POSITION_RATE = 0.6;

/** The bending joints of the front and the rear V, in action order. */
const V_JOINTS = [[6, 7], [9, 10]];
/** A V joint this close to 0 (rad) counts as straight. */
const STRAIGHT_RAD = 0.03;
/** How fast the clamp preset closes a V (velocity action). */
const PRESET_CLOSE = 0.6;

const clamp1 = (x) => Math.max(-1, Math.min(1, x));

/**
 * The V keys' stops: opening a V (↑↓ only, velocity mode) stops at straight, and closing it
 * stops once its three wheels are on the wall; the joint inputs in `input` are changed in place.
 */
function stopAtStraightAndClamped(frame, modes, input) {
  V_JOINTS.forEach((joints, v) => {
    for (const i of joints) {
      if (modes[i] === "position") continue;
      const q = frame.joints[i - 6];
      if (input[i] < 0 && q >= 0 && q <= STRAIGHT_RAD) input[i] = 0;
      if (input[i] > 0 && frame.clamped[v]) input[i] = 0;
    }
  });
}
const dead = (x) => (Math.abs(x) < DEAD_ZONE ? 0 : (x - Math.sign(x) * DEAD_ZONE) / (1 - DEAD_ZONE));
const strongest = (a, b) => (Math.abs(a) >= Math.abs(b) ? a : b);

/**
 * The position-mode action in [-1, 1] that asks for angle `q` (rad) of a joint whose scene
 * range is `[min, max]`: −1 asks for `min`, 1 for `max`.
 */
export function positionAction([min, max], q) {
  const mid = 0.5 * (min + max);
  const half = 0.5 * (max - min);
  return clamp1((q - mid) / half);
}

export class Teleop {
  /** `hooks` may have `change()` (group or wheel set changed), `skill(id)`, `command(name)`. */
  constructor(hooks = {}) {
    this.hooks = hooks;
    this.keys = new Set();
    this.group = 0;
    this.wheelSet = 0;
    this.targets = new Array(12).fill(0);
    this.primed = false;
    this.padButtons = [];
    this.padName = null;
    this.action = new Array(12).fill(0);
    this.active = false;
    this.ranges = null;
    window.addEventListener("keydown", (e) => this.keydown(e));
    window.addEventListener("keyup", (e) => this.keys.delete(e.code));
    window.addEventListener("blur", () => this.keys.clear());
  }

  selectGroup(i) {
    this.group = (i + GROUPS.length) % GROUPS.length;
    if (this.hooks.change) this.hooks.change();
  }

  selectWheelSet(i) {
    this.wheelSet = (i + WHEEL_SETS.length) % WHEEL_SETS.length;
    if (this.hooks.change) this.hooks.change();
  }

  keydown(e) {
    const t = e.target;
    if (t && (t.tagName === "INPUT" || t.tagName === "SELECT" || t.tagName === "TEXTAREA")) return;
    if (e.ctrlKey || e.metaKey || e.altKey) return;
    const code = e.code;
    if (code.startsWith("Arrow") || code === "Space") e.preventDefault();
    if (e.repeat) {
      this.keys.add(code);
      return;
    }
    this.keys.add(code);
    const digit = GROUPS.findIndex((g) => `Digit${g.key}` === code || `Numpad${g.key}` === code);
    if (digit >= 0) this.selectGroup(digit);
    else if (code === "KeyQ") this.selectWheelSet(this.wheelSet + 1);
    const skill = SKILLS.find((s) => `Key${s.key}` === code);
    if (skill && this.hooks.skill) this.hooks.skill(skill.id);
    const commands = { KeyP: "toggle-pause", KeyN: "step", KeyR: "reset", KeyF: "cam-follow",
      KeyO: "cam-orbit", KeyV: "cam-nose", KeyT: "pipe-look", KeyH: "help" };
    if (commands[code] && this.hooks.command) this.hooks.command(commands[code]);
  }

  /** Takes the joints' position ranges from a `scene` message (its `actuators`, in action order). */
  setScene(scene) {
    this.ranges = scene.actuators.map((a) => a.range_rad);
    this.unprime();
  }

  /** The position-mode action of actuator `i` (a joint) for its frame angle. */
  jointAction(frame, i) {
    return positionAction(this.ranges[i], frame.joints[i - 6]);
  }

  /** Starts from the robot's pose: position set-points where the joints are now. */
  prime(frame) {
    for (let i = 6; i < 12; i++) this.targets[i] = this.jointAction(frame, i);
    this.primed = true;
  }

  /**
   * Starts a posture preset: `straighten` opens both Vs to straight, `clamp` closes each V
   * until its three wheels are on the wall; null cancels. A joint key or stick cancels it too.
   */
  setPreset(name) {
    this.preset = name;
  }

  /** The preset's joint inputs into `input` (velocity-mode speeds); ends it when reached or overridden. */
  presetInput(frame, input, overridden) {
    if (!this.preset || !frame) return;
    if (overridden) {
      this.preset = null;
      return;
    }
    let done = true;
    V_JOINTS.forEach((joints, v) => {
      for (const i of joints) {
        const q = frame.joints[i - 6];
        if (this.preset === "straighten") {
          if (Math.abs(q) > STRAIGHT_RAD) done = false;
          input[i] = clamp1(-2 * q);
          if (frame.modes[i] === "position") this.targets[i] = positionAction(this.ranges[i], 0);
        } else if (!frame.clamped[v]) {
          done = false;
          input[i] = PRESET_CLOSE;
        }
      }
    });
    if (done) this.preset = null;
  }

  /** Forgets the pose, so the next `compute` starts from the robot's joints again. */
  unprime() {
    this.primed = false;
  }

  pad() {
    const pads = navigator.getGamepads ? Array.from(navigator.getGamepads()).filter(Boolean) : [];
    const p = pads[0];
    this.padName = p ? p.id : null;
    if (!p) return { drive: 0, a: 0, b: 0, brake: false };
    const pressed = p.buttons.map((b) => b.pressed);
    const edge = (i) => pressed[i] && !this.padButtons[i];
    if (edge(4)) this.selectGroup(this.group - 1);
    if (edge(5)) this.selectGroup(this.group + 1);
    if (edge(14)) this.selectWheelSet(this.wheelSet - 1);
    if (edge(15)) this.selectWheelSet(this.wheelSet + 1);
    for (const s of SKILLS) if (edge(s.button) && this.hooks.skill) this.hooks.skill(s.id);
    if (edge(9) && this.hooks.command) this.hooks.command("toggle-pause");
    this.padButtons = pressed;
    const ax = (i) => dead(p.axes[i] || 0);
    return { drive: -ax(1), a: -ax(3), b: ax(2), brake: pressed[3] };
  }

  /**
   * The action to send now, given the latest frame's control modes and `dt` seconds since the
   * last one; null before the scene.
   */
  compute(frame, dt) {
    if (!this.ranges) return null;
    if (!this.primed && frame) this.prime(frame);
    const k = this.keys;
    const key = (pos, neg) => (k.has(pos) ? 1 : 0) - (k.has(neg) ? 1 : 0);
    const pad = this.pad();
    const fine = k.has("ShiftLeft") || k.has("ShiftRight") ? FINE : 1;
    const drive = strongest(key("KeyW", "KeyS"), pad.drive) * fine;
    const a = strongest(key("ArrowUp", "ArrowDown"), pad.a) * fine;
    const b = strongest(key("ArrowRight", "ArrowLeft"), pad.b) * fine;
    const stopped = k.has("Space") || pad.brake;
    this.active = !stopped && (drive !== 0 || a !== 0 || b !== 0);

    const out = new Array(12).fill(0);
    const modes = frame ? frame.modes : [];
    const wheels = WHEEL_SETS[this.wheelSet].wheels;
    if (!stopped) for (const w of wheels) out[w] = clamp1(drive);

    const group = GROUPS[this.group];
    const input = new Array(12).fill(0);
    if (!stopped) {
      if (group.joints.length === 2) {
        const [outer, inner] = group.joints;
        input[outer] = clamp1(a + b);
        input[inner] = clamp1(a - b);
      } else {
        input[group.joints[0]] = clamp1(a + b);
      }
    }
    this.presetInput(frame, input, a !== 0 || b !== 0);
    if (frame && b === 0) stopAtStraightAndClamped(frame, modes, input);
    for (let i = 6; i < 12; i++) {
      if (modes[i] === "position") {
        this.targets[i] = clamp1(this.targets[i] + input[i] * POSITION_RATE * dt);
        out[i] = this.targets[i];
      } else {
        out[i] = input[i];
        if (frame) this.targets[i] = this.jointAction(frame, i);
      }
    }
    this.action = out.map((v) => Math.round(v * 1000) / 1000);
    return this.action;
  }
}
