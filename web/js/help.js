// The key help dialog ("? Help" or H; Esc closes it): the keyboard and gamepad tables from
// teleop.js.

import { onEscape } from "./dialogs.js";
import { $ } from "./dom.js";
import { KEY_HELP, PAD_HELP } from "./teleop.js";

function rows(table, title, entries) {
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
}

/** Shows (`show`) or hides the help. */
export function showHelp(show) {
  $("help").classList.toggle("hidden", !show);
}

/** Shows the help if it is hidden, hides it otherwise. */
export function toggleHelp() {
  showHelp($("help").classList.contains("hidden"));
}

/** Fills the help's tables and wires its buttons; a click beside the dialog or Esc closes it. */
export function setupHelp() {
  onEscape(() => {
    if ($("help").classList.contains("hidden")) return false;
    showHelp(false);
    return true;
  });
  rows($("help-keys"), "Keyboard", KEY_HELP);
  rows($("help-pad"), "Gamepad", PAD_HELP);
  $("help-btn").addEventListener("click", () => showHelp(true));
  $("help-close").addEventListener("click", () => showHelp(false));
  $("help").addEventListener("click", (e) => {
    if (e.target === $("help")) showHelp(false);
  });
}
