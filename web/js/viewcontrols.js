// The buttons over the 3D view: the camera (follow, orbit, nose) and the pipe's look (glass,
// cut-away, opaque), also reached by keys.

import { $ } from "./dom.js";

const LOOKS = ["glass", "cutaway", "opaque"];

export class ViewControls {
  /** Wires the camera and look buttons to `view` (a View3D). */
  constructor(view) {
    this.view = view;
    for (const b of $("cameras").children) b.addEventListener("click", () => this.setCamera(b.dataset.cam));
    for (const b of $("pipe-looks").children) b.addEventListener("click", () => this.setLook(b.dataset.look));
  }

  /** Switches the camera to `mode` (`follow`, `orbit` or `nose`). */
  setCamera(mode) {
    this.view.setCamera(mode);
    for (const b of $("cameras").children) b.classList.toggle("on", b.dataset.cam === mode);
  }

  /** Draws the pipe as `look` (`glass`, `cutaway` or `opaque`). */
  setLook(look) {
    this.view.setLook(look);
    for (const b of $("pipe-looks").children) b.classList.toggle("on", b.dataset.look === look);
  }

  /** The next look after the current one. */
  cycleLook() {
    this.setLook(LOOKS[(LOOKS.indexOf(this.view.look) + 1) % LOOKS.length]);
  }
}
