// The one path from a session's scene and frames to the 3D view, the panels, the plots and
// the driving aids, used by the live session (current.js) and by a replay (replay.js) alike.

import { $ } from "./dom.js";

export class Display {
  /** Shows scenes and frames in `view` (View3D), `panels` (Panels), `plots` (Plots) and `aids` (DrivingAids). */
  constructor(view, panels, plots, aids) {
    this.view = view;
    this.panels = panels;
    this.plots = plots;
    this.aids = aids;
  }

  /** Forgets the episode shown. */
  reset() {
    this.panels.reset();
    this.plots.reset();
    this.aids.reset();
  }

  /** Draws a `scene` message of a session in `mode` (`free` or `study`): the pipe and the robot, the panels' actuators. */
  scene(scene, mode) {
    this.view.setScene(scene);
    this.panels.setScene(scene);
    this.aids.setScene(scene, mode);
    $("placeholder").classList.add("hidden");
  }

  /** Takes a `frame` message: the 3D view moves at once, the panels see every frame. */
  frame(f) {
    this.view.setFrame(f);
    this.panels.update(f);
    this.aids.update(f);
  }

  /**
   * Draws the panels for the latest frame `f` (a few times a second), with the action it
   * applied when `command` (a viewer that sends none), and `hud` as the view's caption.
   */
  draw(f, command, hud) {
    this.panels.render();
    this.aids.render(f);
    if (command) this.panels.showCommand(f.action);
    $("hud").textContent = hud;
  }
}
