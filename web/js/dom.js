// Small DOM helpers shared by the drive page's modules.

/** The element with id `id`. */
export const $ = (id) => document.getElementById(id);

/** A button labelled `label` that calls `onClick`, with an optional tooltip. */
export function button(label, onClick, title = "") {
  const b = document.createElement("button");
  b.textContent = label;
  if (title) b.title = title;
  b.addEventListener("click", onClick);
  return b;
}

/** `s` with the HTML special characters escaped, for text put into `innerHTML`. */
export function escapeHtml(s) {
  return String(s).replace(/[&<>"']/g, (c) => `&#${c.charCodeAt(0)};`);
}
