// The page's dialogs and `Esc`: an in-page confirmation (`confirmDialog`, used before ending or
// leaving a study episode) and the one `Esc` handler that closes the topmost open dialog —
// the confirmation, then whatever registered with `onEscape` (the key help, the end-of-episode
// box), in that order.

import { $ } from "./dom.js";

/** Closers tried in order on `Esc`: each closes its dialog and returns true if it was open. */
const closers = [];

/** Registers `close` to be tried on `Esc` (after the confirmation and earlier registrations). */
export function onEscape(close) {
  closers.push(close);
}

/** The confirmation's pending answer, while it is open. */
let answer = null;

function settle(ok) {
  if (!answer) return false;
  const resolve = answer;
  answer = null;
  $("confirm").classList.add("hidden");
  resolve(ok);
  return true;
}

/**
 * Asks in the page (never `window.confirm`, which blocks the page): `title`, `text` and the
 * confirming button's `confirm` label. Resolves true when confirmed, false when cancelled
 * (Cancel, `Esc` or a click beside the dialog).
 */
export function confirmDialog({ title, text, confirm }) {
  settle(false);
  $("confirm-title").textContent = title;
  $("confirm-text").textContent = text;
  $("confirm-ok").textContent = confirm;
  $("confirm").classList.remove("hidden");
  $("confirm-ok").focus();
  return new Promise((resolve) => {
    answer = resolve;
  });
}

$("confirm-ok").addEventListener("click", () => settle(true));
$("confirm-cancel").addEventListener("click", () => settle(false));
$("confirm").addEventListener("click", (e) => {
  if (e.target === $("confirm")) settle(false);
});
window.addEventListener(
  "keydown",
  (e) => {
    if (e.key !== "Escape") return;
    if (settle(false) || closers.some((close) => close())) {
      e.preventDefault();
      e.stopPropagation();
    }
  },
  true,
);
