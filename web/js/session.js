// One session's WebSocket: the scene, the frames, events and errors (server/PROTOCOL.md,
// "WebSocket"), and the messages a viewer sends.

import { wsUrl } from "./api.js";

export class SessionSocket {
  /**
   * Connects to session `id`. `handlers` may have `scene(msg)`, `frame(msg)`, `event(msg)`,
   * `error(msg)` (a rejected message) and `closed(reason)`.
   */
  constructor(id, handlers) {
    this.id = id;
    this.handlers = handlers;
    this.inControl = false;
    this.closedByUs = false;
    this.sent = 0;
    this.ws = new WebSocket(wsUrl(id));
    this.opened = new Promise((resolve, reject) => {
      this.ws.addEventListener("open", () => resolve(), { once: true });
      this.ws.addEventListener("error", () => reject(new Error(`cannot connect to session ${id}`)), {
        once: true,
      });
    });
    this.ws.addEventListener("message", (e) => this.receive(e.data));
    this.ws.addEventListener("close", (e) => {
      this.inControl = false;
      if (!this.closedByUs) this.call("closed", e.reason || "the connection closed");
    });
  }

  call(name, arg) {
    const handler = this.handlers[name];
    if (handler) handler(arg);
  }

  receive(text) {
    let msg;
    try {
      msg = JSON.parse(text);
    } catch {
      this.call("error", { code: "bad_json", message: "the server sent something that is not JSON" });
      return;
    }
    if (msg.type === "event") {
      if (msg.event === "control_granted") this.inControl = true;
      if (msg.event === "control_released" || msg.event === "control_denied") this.inControl = false;
    }
    this.call(msg.type, msg);
  }

  get open() {
    return this.ws.readyState === WebSocket.OPEN;
  }

  send(msg) {
    if (!this.open) return false;
    this.ws.send(JSON.stringify(msg));
    this.sent += 1;
    return true;
  }

  takeControl() {
    return this.send({ type: "take_control" });
  }

  releaseControl() {
    this.inControl = false;
    return this.send({ type: "release_control" });
  }

  action(values) {
    return this.send({ type: "action", action: values });
  }

  skill(name) {
    return this.send({ type: "skill", skill: name });
  }

  speed(factor) {
    return this.send({ type: "speed", factor });
  }

  close() {
    this.closedByUs = true;
    this.ws.close();
  }
}
