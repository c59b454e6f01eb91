// Opens a replay in headless Chromium and prints how long the page took to show its first
// frame (the Replay card's `data-opened-ms`: info, scene, series and the first chunk fetched,
// the scene built and the frame drawn), then scrubs to the middle and prints how long that
// frame took to show.
//
//   node tests/measure/open-replay.mjs BASE_URL REPLAY_ID
//
// playwright-core comes from tests/browser/node_modules (`npm ci` there); Chromium is
// $PIRATE_CHROMIUM, else /usr/bin/chromium.

import { createRequire } from "node:module";

const require = createRequire(new URL("../browser/package.json", import.meta.url));
const { chromium } = require("playwright-core");
const [base, id] = process.argv.slice(2);
const browser = await chromium.launch({
  executablePath: process.env.PIRATE_CHROMIUM || "/usr/bin/chromium",
  headless: true,
  args: ["--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--disable-gpu-compositing", "--no-sandbox"],
});
const page = await browser.newPage({ viewport: { width: 1440, height: 900 } });
await page.goto(`${base}/index.html#replay=${id}`);
await page.waitForFunction(() => document.getElementById("replay-card").dataset.frame === "0", null, { timeout: 60000 });
const opened = await page.locator("#replay-card").getAttribute("data-opened-ms");
const frames = Number(await page.locator("#replay-scrub").getAttribute("max")) + 1;
const mid = Math.floor(frames / 2);
const scrubbed = await page.evaluate(async (v) => {
  const t0 = performance.now();
  const el = document.getElementById("replay-scrub");
  el.value = String(v);
  el.dispatchEvent(new Event("input"));
  while (document.getElementById("replay-card").dataset.frame !== String(v)) await new Promise((r) => setTimeout(r, 5));
  return performance.now() - t0;
}, mid);
console.log(`replay ${id} (${frames} frames) opened in Chromium in ${opened} ms; frame ${mid} shown ${scrubbed.toFixed(0)} ms after the scrub`);
await browser.close();
