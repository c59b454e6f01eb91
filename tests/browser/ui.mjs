// Browser test of the UI in headless Chromium: an agent session's progress rises and the 3D
// view draws it (follow, orbit, cut-away), the keyboard drives a human session, a second page
// watches it read-only, a human master picks skills by button and key, study mode hides the 3D
// view and records the trial, ending a study episode asks first (Esc cancels) and records it as
// an aborted trial with its recording, the results page lists them with their recordings, the
// mode filter and both CSVs (one row per trial), errors show the server's message, and at
// 1280×720, 1024×700, 800×900 and 1600×900 no panel overlaps the 3D view, the view is wide enough, the
// page does not scroll sideways, the end-of-episode box leaves the view's toolbars free, and
// Esc closes the end-of-episode box and the key help. The page takes the joint ranges and the contact threshold
// from the scene message: a page whose scene is altered on the way shows and sends what the
// altered scene says. Screenshots of every step go to the artifact directory. Any console
// error, page error or failed request fails the test.
//
// Then a finished scripted episode is replayed from the session list and from the results
// page: scrubbed to the middle (the 3D view and the panels show that stored frame's values),
// stepped frame by frame, jumped to a skill switch, played; its plots draw, and at the four
// window sizes no panel overlaps the view. A scenario of the server's --scenarios directory
// is listed and previewed. Screenshots of the live view, the replay and the plots also go to
// DOCS_DIR when it is given (the README shows them from docs/screenshots/).
//
//   node tests/browser/ui.mjs http://127.0.0.1:PORT ARTIFACT_DIR [DOCS_DIR]
//
// Chromium: $PIRATE_CHROMIUM, else /usr/bin/chromium.

import { mkdirSync, writeFileSync } from "node:fs";
import { join } from "node:path";
import { chromium } from "playwright-core";
import { PNG } from "pngjs";

const [base, artifacts, docs] = process.argv.slice(2);
if (!base || !artifacts) {
  console.error("usage: node ui.mjs BASE_URL ARTIFACT_DIR");
  process.exit(2);
}
mkdirSync(artifacts, { recursive: true });
const executablePath = process.env.PIRATE_CHROMIUM || "/usr/bin/chromium";
const started = Date.now();
const problems = [];
/** Requests to this URL part are expected to fail (the step that checks error messages). */
let expectedFailure = null;
let shots = 0;

const log = (msg) => console.log(`[${((Date.now() - started) / 1000).toFixed(1)} s] ${msg}`);

const expected = (url) => expectedFailure !== null && url.includes(expectedFailure);

function watch(page, label) {
  page.on("console", (m) => {
    if (m.type() === "error" && !expected(m.location().url || "")) {
      problems.push(`${label} console error: ${m.text()}`);
    }
  });
  page.on("pageerror", (e) => problems.push(`${label} page error: ${e.message}`));
  page.on("requestfailed", (r) => {
    const failure = r.failure() ? r.failure().errorText : "";
    if (!r.url().endsWith(".rrd") && failure !== "net::ERR_ABORTED") {
      problems.push(`${label} request failed: ${r.url()} ${failure}`);
    }
  });
  page.on("response", (r) => {
    if (r.status() >= 400 && !expected(r.url())) problems.push(`${label} HTTP ${r.status()} for ${r.url()}`);
  });
}

async function shot(page, name) {
  shots += 1;
  const file = join(artifacts, `${String(shots).padStart(2, "0")}-${name}.png`);
  await page.screenshot({ path: file });
  log(`screenshot ${file}`);
  return file;
}

/** Saves a screenshot of `target` (a page or a locator) as DOCS_DIR/NAME.png, when DOCS_DIR is given. */
async function docShot(target, name) {
  if (!docs) return;
  mkdirSync(docs, { recursive: true });
  await target.screenshot({ path: join(docs, `${name}.png`) });
  log(`documentation screenshot ${join(docs, `${name}.png`)}`);
}

/** The element's own screenshot (scrolled into view) must be a picture, as in `assertDrawn`. */
async function assertElementDrawn(page, selector, what, minColours) {
  const png = PNG.sync.read(await page.locator(selector).screenshot());
  const v = variety(png);
  log(`${what}: ${v.colours} colours, ${(v.differing * 100).toFixed(0)}% of pixels drawn`);
  if (v.colours < minColours || v.differing < 0.05) {
    throw new Error(`${what} looks blank (${v.colours} colours, ${(v.differing * 100).toFixed(1)}% drawn)`);
  }
}

/** Every plot's number of points (`data-points` of each `[data-plot]`). */
const plotPoints = (page) => page.$$eval("[data-plot]", (els) => els.map((e) => Number(e.dataset.points)));

/** How many distinct colours (quantised to 4 bits a channel) a decoded PNG has, and the share of pixels that differ from the first. */
function variety(png) {
  const { width, height, data } = png;
  const colours = new Set();
  let differ = 0;
  for (let o = 0; o < width * height * 4; o += 4) {
    colours.add(((data[o] >> 4) << 8) | ((data[o + 1] >> 4) << 4) | (data[o + 2] >> 4));
    if (data[o] !== data[0] || data[o + 1] !== data[1] || data[o + 2] !== data[2]) differ++;
  }
  return { colours: colours.size, differing: differ / (width * height) };
}

/** The element's screenshot must be a picture: many colours, most pixels not the background. */
async function assertDrawn(page, selector, what, minColours = 12) {
  const box = await page.locator(selector).boundingBox();
  if (!box) throw new Error(`${what} is not on the page`);
  const png = PNG.sync.read(await page.screenshot({ clip: box }));
  const v = variety(png);
  log(`${what}: ${v.colours} colours, ${(v.differing * 100).toFixed(0)}% of pixels drawn`);
  if (v.colours < minColours || v.differing < 0.05) {
    throw new Error(`${what} looks blank (${v.colours} colours, ${(v.differing * 100).toFixed(1)}% drawn)`);
  }
}

/** The latest `scene` message each page received (pages listened to with `keepScenes`). */
const scenes = new Map();

function keepScenes(page) {
  page.on("websocket", (ws) =>
    ws.on("framereceived", ({ payload }) => {
      if (typeof payload === "string" && payload.includes('"type":"scene"')) scenes.set(page, JSON.parse(payload));
    }),
  );
}

/** Each wheel's normal force as the wheels panel shows it (N), and whether it marks the wheel on the wall. */
const wheelContacts = (page) =>
  page.evaluate(() =>
    [...document.querySelectorAll("#wheels tr")].slice(1).map((row) => ({
      force: parseFloat(row.cells[3].textContent),
      on: row.querySelector(".contact").classList.contains("on"),
    })),
  );

const number = async (page, selector) => parseFloat(await page.locator(selector).innerText());

async function waitUntil(page, what, fn, arg, timeout = 30000) {
  try {
    await page.waitForFunction(fn, arg, { timeout, polling: 100 });
  } catch (e) {
    await shot(page, `timeout-${what.replace(/\W+/g, "-")}`);
    throw new Error(`timed out after ${timeout / 1000} s waiting for ${what}`);
  }
}

/** Whether two rectangles share more than half a pixel each way. */
const overlaps = (a, b) => Math.min(a.right, b.right) - Math.max(a.left, b.left) > 0.5 && Math.min(a.bottom, b.bottom) - Math.max(a.top, b.top) > 0.5;

/**
 * At the current window size: no panel, tab bar or top bar overlaps the 3D view, the view is at
 * least 400 px wide (and half the window from 1024 px up), the page does not scroll sideways,
 * and the end-of-episode box, when shown, leaves the view's toolbars free.
 */
async function checkLayout(page, width, height, needBox = true) {
  const m = await page.evaluate(() => {
    const rect = (e) => {
      const r = e.getBoundingClientRect();
      return { left: r.left, right: r.right, top: r.top, bottom: r.bottom, width: r.width, height: r.height };
    };
    const shown = (e) => e.getClientRects().length > 0;
    const panels = [...document.querySelectorAll(".topbar, .sidebar, .panel-tabs")].filter(shown).map((e) => ({ name: e.className, ...rect(e) }));
    const box = document.getElementById("trial-result");
    return {
      view: rect(document.getElementById("view3d")),
      panels,
      inner: window.innerWidth,
      scroll: Math.max(document.documentElement.scrollWidth, document.body.scrollWidth),
      box: shown(box) ? rect(box) : null,
      bars: ["view-toolbar", "bottom-bar"].map((id) => ({ name: id, ...rect(document.getElementById(id)) })),
    };
  });
  const where = `at ${width}×${height}`;
  for (const p of m.panels) {
    if (overlaps(p, m.view)) throw new Error(`${where} ${p.name} overlaps the 3D view: ${JSON.stringify(p)} ${JSON.stringify(m.view)}`);
    if (p.name.startsWith("sidebar") && p.height < 150) throw new Error(`${where} ${p.name} is ${p.height} px high`);
  }
  const least = Math.min(width, Math.max(400, width >= 1024 ? width / 2 : 0));
  if (m.view.width < least || m.view.right > m.inner + 0.5) throw new Error(`${where} the 3D view is ${m.view.width} px wide (at least ${least}) ending at ${m.view.right}`);
  if (m.scroll > m.inner) throw new Error(`${where} the page is ${m.scroll} px wide: it scrolls sideways`);
  if (needBox && !m.box) throw new Error(`${where} the end-of-episode box is not shown`);
  for (const bar of m.bars) {
    if (m.box && overlaps(bar, m.box)) throw new Error(`${where} the end-of-episode box covers ${bar.name}`);
  }
  log(`${where}: view ${m.view.width.toFixed(0)}×${m.view.height.toFixed(0)} px, panels ${m.panels.map((p) => `${p.name} ${p.width.toFixed(0)}×${p.height.toFixed(0)}`).join(", ")}`);
}

async function startSession(page, { scenario, controller, speed, mode = "free", operator = "" }) {
  await page.selectOption("#scenario", scenario);
  await page.selectOption("#controller", controller);
  await page.selectOption("#mode", mode);
  await page.selectOption("#speed", String(speed));
  if (operator) await page.fill("#operator", operator);
  // A session still shown from before must not pass for the new one.
  const before = await page.evaluate(() => document.getElementById("session-id").textContent);
  await page.click("#start");
  await waitUntil(page, "the new session's first frame", (prev) => {
    const id = document.getElementById("session-id").textContent;
    return id !== "" && id !== prev && document.getElementById("steps").textContent !== "—";
  }, before);
  return page.evaluate(() => document.getElementById("session-id").textContent);
}

async function endSession(page) {
  await page.click("#end");
  await waitUntil(page, "the session to end and its panels to clear", () =>
    document.getElementById("conn").textContent === "no session" && document.getElementById("steps").textContent === "—");
}

/** The window sizes whose layout is checked (800×900, with its tabs, last). */
const LAYOUTS = [[1280, 720], [1024, 700], [1600, 900], [800, 900]];

const browser = await chromium.launch({
  executablePath,
  headless: true,
  // WebGL in SwiftShader; the page composited in software, which keeps screenshots fast.
  args: ["--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--disable-gpu-compositing", "--no-sandbox"],
});
const context = await browser.newContext({ viewport: { width: 1440, height: 900 } });
const page = await context.newPage();
watch(page, "page");
keepScenes(page);
let failed = null;

try {
  log(`opening ${base}/`);
  await page.goto(`${base}/`);
  await waitUntil(page, "the scenario list", () => document.querySelectorAll("#scenario option").length > 3);
  await shot(page, "empty");

  // 0. The controllers are grouped by kind, each agent with its card's description.
  const groups = await page.evaluate(() =>
    [...document.querySelectorAll("#controller optgroup")].map((g) => ({
      label: g.label,
      values: [...g.querySelectorAll("option")].map((o) => o.value),
      described: [...g.querySelectorAll("option")].every((o) => o.value === "human" || o.title.length > 0),
    })),
  );
  const groupOf = (value) => groups.find((g) => g.values.includes(value))?.label;
  if (groupOf("agent:scripted") !== "Built-in agents" || groupOf("human") !== "Human") {
    throw new Error(`controller groups: ${JSON.stringify(groups.map((g) => g.label))}`);
  }
  if (groupOf("agent:hrl-visual-enter-turn") !== "Learned skills (under the scripted master)") {
    throw new Error(`a learned skill is not in the skills group: ${JSON.stringify(groups)}`);
  }
  if (!groups.every((g) => g.described)) throw new Error("an agent option has no description");
  log(`controller groups: ${groups.map((g) => `${g.label} (${g.values.length})`).join(", ")}`);

  // 1. An agent drives; its progress rises in the panel.
  const agentId = await startSession(page, { scenario: "eval-5-junction", controller: "agent:scripted", speed: 4 });
  log(`agent session ${agentId}`);
  const p0 = await number(page, "#progress");
  await waitUntil(page, "the agent's progress to rise by 0.6 m", (p) => parseFloat(document.getElementById("progress").textContent) > p + 0.6, p0, 45000);
  const p1 = await number(page, "#progress");
  log(`agent progress ${p0.toFixed(2)} → ${p1.toFixed(2)} m`);
  await assertDrawn(page, "#view3d canvas", "3D view (follow camera)");
  await shot(page, "agent-follow");
  await docShot(page, "live");
  const livePoints = await plotPoints(page);
  if (livePoints.length !== 5 || livePoints.some((n) => n < 2)) throw new Error(`the live plots are empty: ${livePoints}`);
  await assertElementDrawn(page, '[data-plot="joints"] canvas', "live joint plot", 6);
  log(`live plots: ${livePoints.join(", ")} points`);
  await page.click('#cameras button[data-cam="orbit"]');
  await page.click('#pipe-looks button[data-look="cutaway"]');
  await page.waitForTimeout(300);
  await assertDrawn(page, "#view3d canvas", "3D view (orbit, cut-away)");
  await shot(page, "agent-orbit-cutaway");
  await page.click('#cameras button[data-cam="follow"]');
  await page.click('#pipe-looks button[data-look="glass"]');
  const skill = await page.locator("#skill").innerText();
  if (!["clamp-drive", "enter-turn", "exit-turn"].includes(skill)) throw new Error(`no skill shown for scripted: ${skill}`);
  log(`active skill ${skill}`);
  await endSession(page);

  // 2. A human drives with the keyboard; the robot moves.
  const humanId = await startSession(page, { scenario: "straight-2m", controller: "human", speed: 2 });
  log(`human session ${humanId}`);
  await waitUntil(page, "control", () => document.getElementById("role").textContent === "in control");
  const before = await number(page, "#progress");
  await page.locator("body").click({ position: { x: 700, y: 500 } });
  await page.keyboard.down("KeyW");
  await waitUntil(page, "the commands panel to show the wheels at +1", () => document.querySelector("#commands b").textContent === "1.00", null, 5000);
  await waitUntil(page, "the robot to move 0.1 m", (b) => parseFloat(document.getElementById("progress").textContent) > b + 0.1, before, 30000);
  await shot(page, "human-driving");
  await page.keyboard.up("KeyW");
  const humanScene = scenes.get(page);
  if (!humanScene || humanScene.session !== humanId) throw new Error("the page's scene message was not seen");
  const threshold = humanScene.contact_threshold_n;
  const contacts = await wheelContacts(page);
  log(`wheel forces ${contacts.map((w) => `${w.force}${w.on ? "*" : ""}`).join(" ")} N (* on the wall, above the scene's ${threshold} N)`);
  const misread = contacts.filter((w) => Math.abs(w.force - threshold) > 0.1 && w.on !== w.force > threshold);
  if (contacts.length !== 6 || misread.length > 0) {
    throw new Error(`the wheels panel disagrees with the scene's contact threshold ${threshold} N: ${JSON.stringify(contacts)}`);
  }
  await page.keyboard.press("Digit2");
  // Opening the rear V (closing may be stopped by its clamp, the V key's stop).
  await page.keyboard.down("ArrowDown");
  await waitUntil(page, "J4 and J5 commanded by the arrow key", () => {
    const values = [...document.querySelectorAll("#commands b")].map((b) => b.textContent);
    return values[9] === "-1.00" && values[10] === "-1.00";
  }, null, 5000);
  await page.keyboard.up("ArrowDown");
  await page.keyboard.press("KeyH");
  await page.locator("#help").waitFor({ state: "visible", timeout: 5000 });
  if ((await page.locator("#help-keys tr").count()) < 10) throw new Error("the key help is short");
  await shot(page, "key-help");
  await page.click("#help-close");
  // Driving aids: the steps left, the free mode's mini-map, the straighten preset through the action.
  const left = await page.locator("#remaining").innerText();
  if (!/^\d+ steps · /.test(left)) throw new Error(`the steps left read ${left}`);
  if (!(await page.locator("#minimap-card").isVisible()) || (await page.locator("#next-bend").innerText()) === "") throw new Error("no mini-map in free mode");
  await page.click('#presets button:text-is("Straighten Vs")');
  await waitUntil(page, "the straighten preset to open the front V", () => {
    const values = [...document.querySelectorAll("#commands b")].map((b) => Number(b.textContent));
    return values[6] < 0 && values[7] < 0;
  }, null, 5000);
  log(`aids: ${left} left, ${await page.locator("#next-bend").innerText()}; Straighten Vs opens the front V`);
  await page.keyboard.down("ArrowDown");
  await page.waitForTimeout(100);
  await page.keyboard.up("ArrowDown");
  const after = await number(page, "#progress");
  log(`human progress ${before.toFixed(3)} → ${after.toFixed(3)} m`);

  // 3. A second page watches the human session read-only.
  const watcher = await context.newPage();
  watch(watcher, "watcher");
  await watcher.goto(`${base}/#session=${humanId}&role=watch`);
  await waitUntil(watcher, "the watcher's frames", () => document.getElementById("steps").textContent !== "—");
  const role = await watcher.locator("#role").innerText();
  if (role !== "watching (read-only)") throw new Error(`the watcher's role reads ${role}`);
  if (!(await watcher.locator("#pause").isDisabled())) throw new Error("a read-only watcher can pause");
  await shot(watcher, "watcher");
  await watcher.close();
  await endSession(page);

  // 4. The page takes the joint ranges and the contact threshold from the scene. A fresh page
  //    whose scene messages are altered on the way in (J3's range moved to [0, max], the
  //    contact threshold above any wheel's force) drives a human session: J3's position
  //    set-point, primed from the joint's angle near 0, is -1 of the altered range, its meter
  //    sits at the range's low end, and no wheel shows on the wall.
  const j3 = humanScene.actuators.findIndex((a) => a.name === "J3");
  const j3Range = humanScene.actuators[j3].range_rad;
  if (!(humanScene.actuators[j3].kind === "joint" && j3Range[0] < 0 && j3Range[1] > 0)) {
    throw new Error(`the scene's J3 has no range about 0: ${JSON.stringify(humanScene.actuators[j3])}`);
  }
  const alteredRange = [0, j3Range[1]];
  const alteredThreshold = 10000;
  const altered = await context.newPage();
  watch(altered, "altered");
  await altered.routeWebSocket(/\/ws(\?.*)?$/, (ws) => {
    const server = ws.connectToServer();
    server.onMessage((message) => {
      if (typeof message === "string" && message.includes('"type":"scene"')) {
        const scene = JSON.parse(message);
        scene.actuators[j3].range_rad = alteredRange;
        scene.contact_threshold_n = alteredThreshold;
        ws.send(JSON.stringify(scene));
      } else {
        ws.send(message);
      }
    });
  });
  await altered.goto(`${base}/`);
  await waitUntil(altered, "the scenario list", () => document.querySelectorAll("#scenario option").length > 3);
  await startSession(altered, { scenario: "straight-2m", controller: "human", speed: 1 });
  await waitUntil(altered, "control of the altered page's session", () => document.getElementById("role").textContent === "in control");
  await waitUntil(altered, "J3's command from the altered range", () => {
    const values = [...document.querySelectorAll("#commands b")].map((b) => parseFloat(b.textContent));
    return values.length === 12 && values[8] <= -0.9;
  }, null, 10000);
  await waitUntil(altered, "a wheel force above the real threshold", (t) =>
    [...document.querySelectorAll("#wheels tr")].slice(1).some((row) => parseFloat(row.cells[3].textContent) > t), threshold, 10000);
  const alteredContacts = await wheelContacts(altered);
  if (alteredContacts.some((w) => w.on)) {
    throw new Error(`the scene says contact is above ${alteredThreshold} N, yet the panel shows wheels on the wall: ${JSON.stringify(alteredContacts)}`);
  }
  const j3Meter = await altered.evaluate(() => {
    const bar = document.querySelectorAll("#joints tr")[3].querySelector(".meter i");
    return { left: bar.style.left, width: bar.style.width };
  });
  const nearPercent = (text, percent) => Math.abs(parseFloat(text) - percent) <= 0.5;
  if (!nearPercent(j3Meter.left, 0) || !nearPercent(j3Meter.width, 50)) {
    throw new Error(`J3's meter is not at the altered range's low end: ${JSON.stringify(j3Meter)}`);
  }
  log(`altered scene: J3 range ${alteredRange.map((x) => x.toFixed(3))} rad, contact above ${alteredThreshold} N: J3 sent at the low end, no wheel on the wall`);
  await shot(altered, "altered-scene");
  await endSession(altered);
  await altered.close();

  // 5. Human as master: the skill buttons and keys choose the scripted agent's skill.
  await startSession(page, { scenario: "straight-2m", controller: "master:scripted", speed: 1 });
  await waitUntil(page, "control of the master session", () => document.getElementById("role").textContent === "in control");
  if (!(await page.locator("#skill-buttons").isVisible())) throw new Error("no skill buttons for a human master");
  await page.click('#skills button[data-skill="enter-turn"]');
  await waitUntil(page, "the skill to become enter-turn", () => document.getElementById("skill").textContent === "enter-turn", null, 10000);
  await page.locator("body").click({ position: { x: 700, y: 500 } });
  await page.keyboard.press("KeyZ");
  await waitUntil(page, "key Z to choose clamp-drive", () => document.getElementById("skill").textContent === "clamp-drive", null, 10000);
  await shot(page, "human-master");
  await endSession(page);

  // 6. Study mode: the 3D view is hidden, the depth image shown; the trial is recorded. An
  //    agent drives alone: the form asks no operator's name for it.
  await page.selectOption("#controller", "agent:scripted");
  await page.selectOption("#mode", "study");
  if (await page.locator("#operator").isVisible()) throw new Error("the form asks an operator's name for an agent");
  const studyId = await startSession(page, {
    scenario: "straight-2m",
    controller: "agent:scripted",
    speed: 8,
    mode: "study",
  });
  log(`study session ${studyId}`);
  if (await page.locator("#view3d").isVisible()) throw new Error("study mode shows the 3D view");
  if (!(await page.locator("#study-depth").isVisible())) throw new Error("study mode hides the depth image");
  if (!(await page.locator("#joints-card").isVisible())) throw new Error("study mode hides the joints");
  for (const hidden of ['[data-plot="reward"]', "#minimap-card", "#progress-card"]) {
    if (await page.locator(hidden).isVisible()) throw new Error(`study mode shows ${hidden}, which the robot's own sensors do not give`);
  }
  if (!(await page.locator('[data-plot="forces"]').isVisible())) throw new Error("study mode hides the wall-force plot");
  await assertDrawn(page, "#study-depth", "study depth image", 4);
  await shot(page, "study-running");
  await waitUntil(page, "the trial to be recorded", () => /Recorded as trial #\d+/.test(document.getElementById("trial-result").textContent), null, 60000);
  const trialText = await page.locator("#trial-result").innerText();
  log(`study: ${trialText.replace(/\s+/g, " ")}`);
  await shot(page, "study-trial-recorded");

  // 6b. A human's study episode ended midway: End asks first (Esc and Cancel keep the
  //     session), then the episode is recorded as aborted.
  const abortId = await startSession(page, {
    scenario: "straight-2m",
    controller: "human",
    speed: 1,
    mode: "study",
    operator: "browser-test",
  });
  log(`study session to abort ${abortId}`);
  await waitUntil(page, "control of the study session", () => document.getElementById("role").textContent === "in control");
  await page.locator("body").click({ position: { x: 700, y: 500 } });
  await page.keyboard.down("KeyW");
  await waitUntil(page, "20 steps of the study episode", () => parseInt(document.getElementById("steps").textContent, 10) > 20, null, 15000);
  await page.keyboard.up("KeyW");
  await page.click("#end");
  await page.locator("#confirm").waitFor({ state: "visible", timeout: 5000 });
  const question = await page.locator("#confirm").innerText();
  if (!question.includes("aborted")) throw new Error(`the confirmation does not say the trial is recorded as aborted: ${question}`);
  await shot(page, "study-end-confirm");
  await page.keyboard.press("Escape");
  await page.locator("#confirm").waitFor({ state: "hidden", timeout: 5000 });
  await page.click("#leave");
  await page.locator("#confirm").waitFor({ state: "visible", timeout: 5000 });
  await page.click("#confirm-cancel");
  await page.locator("#confirm").waitFor({ state: "hidden", timeout: 5000 });
  await page.waitForTimeout(300);
  if ((await page.locator("#session-id").textContent()) !== abortId || (await page.locator("#conn").textContent()) === "no session") {
    throw new Error("cancelling End or Leave left the study session");
  }
  await page.click("#end");
  await page.click("#confirm-ok");
  await waitUntil(page, "the aborted session to end", () => document.getElementById("conn").textContent === "no session");

  // 7. The results page lists the trial, with the CSV, the plot and the recording link.
  await page.goto(`${base}/results.html`);
  await waitUntil(page, "the results table", () => document.querySelectorAll(".results-table tr").length > 1);
  const row = page.locator('[data-scenario="straight-2m"] tr[data-controller="agent:scripted"]');
  if ((await row.count()) !== 1) throw new Error("no scripted row for straight-2m on the results page");
  const trialRow = page.locator(`#trials tr[data-session="${studyId}"]`);
  await trialRow.waitFor({ timeout: 10000 });
  const trialCells = await trialRow.innerText();
  if (!trialCells.includes("study")) throw new Error(`the trial row lacks its mode: ${trialCells}`);
  const abortedRow = page.locator(`#trials tr[data-session="${abortId}"]`);
  await abortedRow.waitFor({ timeout: 10000 });
  const abortedCells = await abortedRow.innerText();
  if (!abortedCells.includes("aborted") || !abortedCells.includes("browser-test")) {
    throw new Error(`the aborted trial's row: ${abortedCells}`);
  }
  const reasons = await page.$$eval("#trials td.failure", (cells) => cells.map((c) => c.textContent));
  if (reasons.length === 0 || reasons.some((r) => !/^[a-z_]+( \(.+\))?$/.test(r))) {
    throw new Error(`end reasons not in the server's snake_case codes: ${JSON.stringify(reasons)}`);
  }
  const abortedRrd = await abortedRow.locator("a.recording").getAttribute("href");
  const abortedResponse = await page.request.get(`${base}${abortedRrd}`);
  const abortedBytes = abortedResponse.ok() ? await abortedResponse.body() : Buffer.alloc(0);
  if (abortedBytes.subarray(0, 4).toString() !== "RRF2") throw new Error(`the aborted trial's recording ${abortedRrd}: HTTP ${abortedResponse.status()}`);
  log(`aborted trial: ${abortedCells.replace(/\s+/g, " ")}; recording ${abortedBytes.length} bytes`);
  const rrd = await trialRow.locator("a.recording").getAttribute("href");
  const rrdResponse = await page.request.get(`${base}${rrd}`);
  if (!rrdResponse.ok()) throw new Error(`recording ${rrd}: HTTP ${rrdResponse.status()}`);
  log(`recording ${rrd}: ${(await rrdResponse.body()).length} bytes`);
  const csvHref = await page.locator("#csv").getAttribute("href");
  const csv = await (await page.request.get(`${base}${csvHref}`)).text();
  if (!csv.startsWith("scenario,controller_kind,controller,trials")) throw new Error(`unexpected CSV: ${csv.slice(0, 80)}`);
  if ((await page.locator(".plot rect.bar").count()) < 1) throw new Error("the results page has no distance bars");
  await assertDrawn(page, '[data-scenario="straight-2m"] .plot', "distance plot", 3);
  await shot(page, "results");

  // 7b. The mode filter: study trials only (the agent's and the aborted one on straight-2m),
  //     then free ones only (eval-5-junction's agent, straight-2m's humans); the per-trial CSV
  //     has one row per trial the filter selects.
  const scripted = '[data-scenario="straight-2m"] tr[data-controller="agent:scripted"]';
  for (const [mode, junction, straightScripted] of [["study", 0, 1], ["free", 1, 0]]) {
    await page.selectOption("#filter-mode", mode);
    await waitUntil(page, `the ${mode} results`, ([m, j, s, sel]) =>
      document.querySelectorAll('[data-scenario="eval-5-junction"]').length === j &&
      document.querySelectorAll(sel).length === s &&
      document.querySelectorAll("#trials tr[data-trial]").length > 0 &&
      [...document.querySelectorAll("#trials tr[data-trial]")].every((r) => r.cells[5].textContent === m),
    [mode, junction, straightScripted, scripted], 10000);
    const trialsHref = await page.locator("#trials-csv").getAttribute("href");
    const summaryHref = await page.locator("#csv").getAttribute("href");
    if (!trialsHref.includes(`mode=${mode}`) || !summaryHref.includes(`mode=${mode}`)) throw new Error(`the CSV links ignore the mode: ${trialsHref} ${summaryHref}`);
    const rows = (await (await page.request.get(`${base}${trialsHref}`)).text()).trim().split("\r\n");
    const listed = await (await page.request.get(`${base}/api/trials?mode=${mode}&limit=1000`)).json();
    if (!rows[0].startsWith("id,session_id,") || rows.length - 1 !== listed.length || listed.length === 0) {
      throw new Error(`the ${mode} trials CSV has ${rows.length - 1} rows for ${listed.length} trials`);
    }
    log(`mode ${mode}: ${listed.length} trials, as many CSV rows`);
  }
  await shot(page, "results-free-only");

  // 8. Errors are shown: the server's message for a missing session, the form's own check.
  expectedFailure = "/api/sessions/no-such-session";
  await page.goto(`${base}/#session=no-such-session&role=watch`);
  await waitUntil(page, "the server's error message", () => document.getElementById("toasts").textContent.includes("session `no-such-session` does not exist"));
  await page.selectOption("#mode", "study");
  await page.click("#start");
  await waitUntil(page, "the missing operator message", () => document.getElementById("toasts").textContent.includes("needs the operator's name"));
  await shot(page, "errors-shown");

  // 9. Layouts: a finished free episode in the 3D view, at three window sizes.
  expectedFailure = null;
  await page.goto(`${base}/`);
  await waitUntil(page, "the scenario list", () => document.querySelectorAll("#scenario option").length > 3);
  await startSession(page, { scenario: "straight-2m", controller: "agent:naive-drive", speed: 16 });
  await waitUntil(page, "the end-of-episode box", () => /Recorded as trial #\d+/.test(document.getElementById("trial-result").textContent), null, 30000);
  for (const [width, height] of LAYOUTS) {
    await page.setViewportSize({ width, height });
    await page.waitForTimeout(400);
    await checkLayout(page, width, height);
    await shot(page, `layout-${width}x${height}`);
  }
  await page.click('#panel-tabs button[data-tab="right"]');
  if (!(await page.locator("#joints-card").isVisible()) || (await page.locator("#new-session").isVisible())) {
    throw new Error("the Sensors tab does not show the sensor panels in place of the session's");
  }
  await checkLayout(page, 800, 900);
  await shot(page, "layout-800x900-sensors");
  await page.keyboard.press("Escape");
  await page.locator("#trial-result").waitFor({ state: "hidden", timeout: 5000 });
  await page.keyboard.press("KeyH");
  await page.locator("#help").waitFor({ state: "visible", timeout: 5000 });
  await page.keyboard.press("Escape");
  await page.locator("#help").waitFor({ state: "hidden", timeout: 5000 });
  log("Esc closed the end-of-episode box and the key help");
  await page.click('#panel-tabs button[data-tab="left"]');
  await endSession(page);
  await page.setViewportSize({ width: 1440, height: 900 });

  // 10. A scenario of the server's --scenarios directory is listed and previewed.
  await page.selectOption("#scenario", "long-bend");
  await page.click("#preview");
  await waitUntil(page, "the preview of long-bend", () => document.getElementById("hud").textContent.startsWith("preview · long-bend"));
  await assertDrawn(page, "#view3d canvas", "preview of long-bend");
  await shot(page, "scenario-preview");

  // 11. Replay: a finished scripted episode, opened from the session list.
  const replayed = await startSession(page, { scenario: "straight-2m", controller: "agent:scripted", speed: 16 });
  await waitUntil(page, "the scripted episode to end", () => /Recorded as trial #\d+/.test(document.getElementById("trial-result").textContent), null, 60000);
  await page.keyboard.press("Escape");
  await page.click("#refresh-sessions");
  const replayButton = page.locator(".session-item", { has: page.locator(`b:text-is("${replayed}")`) }).locator('button:text-is("Replay")');
  await replayButton.waitFor({ timeout: 10000 });
  await replayButton.click();
  await waitUntil(page, "the replay's first frame", () => document.getElementById("replay-card").dataset.frame === "0" && document.body.classList.contains("replaying"));
  const replayId = (await page.locator("#replay-id").textContent()).trim();
  const replayInfo = await (await page.request.get(`${base}/api/replays/${replayId}`)).json();
  log(`replay ${replayId}: ${replayInfo.frames} frames, ${replayInfo.marks.length} marks, opened in ${await page.locator("#replay-card").getAttribute("data-opened-ms")} ms`);
  if ((await page.locator("#new-session").isVisible()) || (await page.locator("#teleop-card").isVisible())) throw new Error("the replay shows the live session's cards");
  const stored = async (i) => JSON.parse((await (await page.request.get(`${base}/api/replays/${replayId}/frames?from=${i}&count=1`)).text()).trim());
  /** The replay shows stored frame `i`: the 3D view's front module and the panels hold its values. */
  const showsFrame = async (i) => {
    await waitUntil(page, `the replay at frame ${i}`, (k) => document.getElementById("replay-card").dataset.frame === String(k), i, 10000);
    const f = await stored(i);
    const shown = await page.evaluate(() => ({
      steps: document.getElementById("steps").textContent,
      progress: document.getElementById("progress").textContent,
      j1: document.querySelectorAll("#joints tr")[1].cells[2].textContent,
      w1: document.querySelectorAll("#wheels tr")[1].cells[2].textContent,
      seq: document.getElementById("view3d").dataset.seq,
      front: document.getElementById("view3d").dataset.front,
      skill: document.getElementById("skill").textContent,
    }));
    const want = {
      steps: String(f.steps),
      progress: `${f.progress_m.toFixed(2)} / ${f.network_length_m.toFixed(2)} m`,
      j1: `${((f.joints[0] * 180) / Math.PI).toFixed(1)}°`,
      w1: f.wheel_speeds[0].toFixed(2),
      seq: String(f.seq),
      front: f.links[0].p.map((v) => v.toFixed(4)).join(","),
      skill: f.skill || "—",
    };
    for (const k of Object.keys(want)) {
      if (shown[k] !== want[k]) throw new Error(`replay frame ${i}: ${k} shows ${shown[k]}, the stored frame has ${want[k]}`);
    }
    return f;
  };
  const mid = Math.floor(replayInfo.frames / 2);
  await page.$eval("#replay-scrub", (el, v) => {
    el.value = String(v);
    el.dispatchEvent(new Event("input"));
  }, mid);
  const midFrame = await showsFrame(mid);
  log(`scrubbed to frame ${mid}: step ${midFrame.steps}, ${midFrame.progress_m.toFixed(3)} m, the view and panels agree`);
  await page.click("#replay-fwd");
  await page.click("#replay-fwd");
  await showsFrame(mid + 2);
  await page.click("#replay-back");
  await showsFrame(mid + 1);
  const switches = replayInfo.marks.filter((m) => m.kind === "skill");
  const prior = switches.filter((m) => m.frame < mid + 1).pop();
  if (!prior) throw new Error(`no skill switch before frame ${mid + 1}: ${JSON.stringify(replayInfo.marks)}`);
  await page.click("#replay-prev-skill");
  const switched = await showsFrame(prior.frame);
  if (switched.skill !== prior.text) throw new Error(`the skill switch at frame ${prior.frame} shows ${switched.skill}, not ${prior.text}`);
  log(`jumped to the skill switch at frame ${prior.frame} (${prior.text})`);
  const series = await (await page.request.get(`${base}/api/replays/${replayId}/series?points=2000`)).json();
  const replayPoints = await plotPoints(page);
  if (replayPoints.some((n) => n !== series.frames.length || n < 2)) throw new Error(`the replay plots have ${replayPoints} points, the series ${series.frames.length}`);
  await assertElementDrawn(page, '[data-plot="forces"] canvas', "replay wall-force plot", 6);
  await page.selectOption("#replay-speed", "4");
  await page.click("#replay-play");
  await waitUntil(page, "the replay to play on", (k) => Number(document.getElementById("replay-card").dataset.frame) > k + 5, prior.frame, 20000);
  await page.click("#replay-play");
  log(`played to frame ${await page.locator("#replay-card").getAttribute("data-frame")}`);
  await page.$eval("#replay-scrub", (el, v) => {
    el.value = String(v);
    el.dispatchEvent(new Event("input"));
  }, mid);
  await showsFrame(mid);
  await shot(page, "replay");
  await docShot(page, "replay");
  await docShot(page.locator("#plots-card"), "plots");
  const rrdHref = await page.locator("#replay-rrd").getAttribute("href");
  const rrdBytes = await (await page.request.get(`${base}${rrdHref}`)).body();
  if (rrdBytes.subarray(0, 4).toString() !== "RRF2") throw new Error(`the replay's recording link ${rrdHref} is not an .rrd`);
  for (const [width, height] of LAYOUTS) {
    await page.setViewportSize({ width, height });
    await page.waitForTimeout(400);
    await checkLayout(page, width, height, false);
    await shot(page, `replay-layout-${width}x${height}`);
  }
  await page.setViewportSize({ width: 1440, height: 900 });

  // 12. The results page links the trial's replay; it opens at its first frame.
  await page.goto(`${base}/results.html`);
  const replayLink = page.locator(`a.replay[href$="replay=${replayId}"]`);
  await replayLink.waitFor({ timeout: 10000 });
  await replayLink.click();
  await waitUntil(page, "the replay from the results page", (id) => document.getElementById("replay-id").textContent === id && document.getElementById("replay-card").dataset.frame === "0", replayId);
  await showsFrame(0);
  await page.click("#replay-close");
  await waitUntil(page, "the replay to close", () => !document.body.classList.contains("replaying") && location.hash === "");
  log("the results page opened the replay; Close replay left it");
} catch (e) {
  failed = e;
  try {
    await shot(page, "failure");
  } catch {
    /* the page may be gone */
  }
}

await browser.close();
writeFileSync(join(artifacts, "problems.txt"), problems.join("\n"));
for (const p of problems) console.error(p);
if (failed) console.error(`FAILED: ${failed.message}`);
const ok = !failed && problems.length === 0;
log(ok ? "browser test passed" : `browser test failed (${problems.length} console/page problems)`);
process.exit(ok ? 0 : 1);
