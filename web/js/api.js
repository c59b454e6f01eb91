// HTTP access to the server's /api (server/PROTOCOL.md), the access token, and the toasts
// that show what went wrong in the server's own words.

const TOKEN_KEY = "pirate-token";

/** The server's access token: `?token=` on the page URL (remembered), else the stored one. */
export function token() {
  const fromUrl = new URLSearchParams(location.search).get("token");
  if (fromUrl) {
    localStorage.setItem(TOKEN_KEY, fromUrl);
    return fromUrl;
  }
  return localStorage.getItem(TOKEN_KEY);
}

/** An error answered by the server: its `ApiError` message and code, and the HTTP status. */
export class ApiError extends Error {
  constructor(message, code, status) {
    super(message);
    this.code = code;
    this.status = status;
  }
}

async function request(method, path, body) {
  const headers = {};
  const t = token();
  if (t) headers.Authorization = `Bearer ${t}`;
  if (body !== undefined) headers["Content-Type"] = "application/json";
  let response;
  try {
    response = await fetch(path, {
      method,
      headers,
      body: body === undefined ? undefined : JSON.stringify(body),
    });
  } catch (e) {
    throw new ApiError(`cannot reach the server: ${e.message}`, "network", 0);
  }
  if (response.status === 204) return null;
  const text = await response.text();
  let data = null;
  try {
    data = text ? JSON.parse(text) : null;
  } catch {
    data = null;
  }
  if (!response.ok) {
    const message = data && data.error ? data.error : `${method} ${path}: HTTP ${response.status}`;
    throw new ApiError(message, data && data.code ? data.code : "http", response.status);
  }
  return data;
}

export const api = {
  scenarios: () => request("GET", "/api/scenarios"),
  scenarioScene: (name, seed) => request("GET", `/api/scenarios/${encodeURIComponent(name)}/scene?seed=${seed}`),
  agents: () => request("GET", "/api/agents"),
  sessions: () => request("GET", "/api/sessions"),
  session: (id) => request("GET", `/api/sessions/${encodeURIComponent(id)}`),
  create: (body) => request("POST", "/api/sessions", body),
  command: (id, command) => request("POST", `/api/sessions/${encodeURIComponent(id)}/${command}`),
  remove: (id) => request("DELETE", `/api/sessions/${encodeURIComponent(id)}`),
  trials: (query = {}) => request("GET", `/api/trials?${new URLSearchParams(query)}`),
  replay: (id) => request("GET", `/api/replays/${encodeURIComponent(id)}`),
  replayScene: (id) => request("GET", `/api/replays/${encodeURIComponent(id)}/scene`),
  replaySeries: (id, points) => request("GET", `/api/replays/${encodeURIComponent(id)}/series?points=${points}`),
  results: (mode = "") => request("GET", mode ? `/api/study/results?${new URLSearchParams({ mode })}` : "/api/study/results"),
};

/** The WebSocket URL of a session, with the token when there is one. */
/** Frames `from` to `from + count - 1` of replay `id`: the frame messages, parsed. */
export async function replayFrames(id, from, count) {
  const path = `/api/replays/${encodeURIComponent(id)}/frames?from=${from}&count=${count}`;
  let response;
  try {
    response = await fetch(path);
  } catch (e) {
    throw new ApiError(`cannot reach the server: ${e.message}`, "network", 0);
  }
  const text = await response.text();
  if (!response.ok) {
    let data = null;
    try {
      data = JSON.parse(text);
    } catch {
      data = null;
    }
    throw new ApiError(data && data.error ? data.error : `GET ${path}: HTTP ${response.status}`, data && data.code ? data.code : "http", response.status);
  }
  return text.split("\n").filter((line) => line).map((line) => JSON.parse(line));
}

export function wsUrl(id) {
  const scheme = location.protocol === "https:" ? "wss" : "ws";
  const t = token();
  const query = t ? `?token=${encodeURIComponent(t)}` : "";
  return `${scheme}://${location.host}/api/sessions/${encodeURIComponent(id)}/ws${query}`;
}

/** Shows a short message at the bottom of the page; `kind` is `info`, `good` or `error`. */
export function toast(message, kind = "info", title = "") {
  const box = document.getElementById("toasts");
  if (!box) return;
  const last = box.lastElementChild;
  if (last && last.dataset.text === message) {
    last.dataset.count = String(Number(last.dataset.count || 1) + 1);
    last.querySelector(".count").textContent = ` ×${last.dataset.count}`;
    clearTimeout(Number(last.dataset.timer));
    last.dataset.timer = String(setTimeout(() => last.remove(), 6000));
    return;
  }
  const el = document.createElement("div");
  el.className = `toast ${kind}`;
  el.dataset.text = message;
  if (title) {
    const b = document.createElement("b");
    b.textContent = title;
    el.append(b);
  }
  el.append(document.createTextNode(message));
  const count = document.createElement("span");
  count.className = "count dim";
  el.append(count);
  box.append(el);
  while (box.children.length > 4) box.firstElementChild.remove();
  el.dataset.timer = String(setTimeout(() => el.remove(), kind === "error" ? 9000 : 5000));
}

/** Shows an error (an `ApiError` or anything thrown) as a toast. */
export function showError(err, title = "Error") {
  const message = err instanceof Error ? err.message : String(err);
  const code = err instanceof ApiError && err.code ? ` (${err.code})` : "";
  toast(`${message}${code}`, "error", title);
}
