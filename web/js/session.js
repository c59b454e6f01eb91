// One session's WebSocket (server/PROTOCOL.md, "WebSocket"): the scene, frames, events and
// errors in, with listeners; `take_control`, `action`, `skill` and `speed` out. Whether this
// viewer holds control is tracked here, from the server's events.

import { wsUrl } from "./api.js";

/** The server's message types, and `closed` for the connection's end. */
const SERVER_TYPES = ["scene", "frame", "episode_ended", "event", "error"];
const TYPES = [...SERVER_TYPES, "closed"];

export class SessionSocket {
  #ws;
  #listeners = new Map(TYPES.map((t) => [t, []]));
  #inControl = false;
  #closeExpected = false;

  /** Connects to session `id`; listen with `on`. */
  constructor(id) {
    this.id = id;
    this.#ws = new WebSocket(wsUrl(id));
    /** Settles when the connection opens (or fails to). */
    this.opened = new Promise((resolve, reject) => {
      this.#ws.addEventListener("open", () => resolve(), { once: true });
      this.#ws.addEventListener("error", () => reject(new Error(`cannot connect to session ${id}`)), {
        once: true,
      });
    });
    this.#ws.addEventListener("message", (e) => this.#receive(e.data));
    this.#ws.addEventListener("close", (e) => {
      this.#inControl = false;
      if (!this.#closeExpected) this.#emit("closed", e.reason || "the connection closed");
    });
  }

  /**
   * Calls `fn(msg)` for each message of `type`: `scene`, `frame`, `episode_ended` (how far it
   * got, why, and the trial it was recorded as), `event`, `error` (a message
   * the server rejected), or `closed` (`fn(reason)`: the connection closed unexpectedly).
   */
  on(type, fn) {
    const list = this.#listeners.get(type);
    if (!list) throw new Error(`no such session message: ${type}`);
    list.push(fn);
    return this;
  }

  /** Whether this viewer holds control of the session. */
  get inControl() {
    return this.#inControl;
  }

  /** Whether the connection is open. */
  get open() {
    return this.#ws.readyState === WebSocket.OPEN;
  }

  /** The server is about to close the connection (`expected`), so `closed` is not reported; `false` undoes it. */
  expectClose(expected = true) {
    this.#closeExpected = expected;
  }

  /** Asks for control; the answer is the event `control_granted` or `control_denied`. */
  takeControl() {
    return this.#send({ type: "take_control" });
  }

  /** Gives control back. */
  releaseControl() {
    this.#inControl = false;
    return this.#send({ type: "release_control" });
  }

  /** Sends the 12 action values; false when the connection is not open. */
  action(values) {
    return this.#send({ type: "action", action: values });
  }

  /** Chooses the skill, as a hierarchical agent's master. */
  skill(name) {
    return this.#send({ type: "skill", skill: name });
  }

  /** Sets the simulation speed (× real time). */
  speed(factor) {
    return this.#send({ type: "speed", factor });
  }

  /** Closes the connection; it is not reported as `closed`. */
  close() {
    this.#closeExpected = true;
    this.#ws.close();
  }

  #emit(type, arg) {
    for (const fn of this.#listeners.get(type)) fn(arg);
  }

  #receive(text) {
    let msg;
    try {
      msg = JSON.parse(text);
    } catch {
      this.#emit("error", { code: "bad_json", message: "the server sent something that is not JSON" });
      return;
    }
    if (!SERVER_TYPES.includes(msg.type)) return;
    if (msg.type === "event") {
      if (msg.event === "control_granted") this.#inControl = true;
      if (msg.event === "control_released" || msg.event === "control_denied") this.#inControl = false;
    }
    this.#emit(msg.type, msg);
  }

  #send(msg) {
    if (!this.open) return false;
    this.#ws.send(JSON.stringify(msg));
    return true;
  }
}
