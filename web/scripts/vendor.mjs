// Copies the three.js and uPlot files the UI loads from node_modules/ into vendor/, so the
// page works from `pirate serve` without npm and without internet access.
// Run `npm install && npm run vendor` in web/ after changing a version in package.json.
import { copyFileSync, mkdirSync, readFileSync, rmSync, writeFileSync } from "node:fs";
import { dirname, join } from "node:path";
import { fileURLToPath } from "node:url";

const web = join(dirname(fileURLToPath(import.meta.url)), "..");
const packages = {
  three: [
    ["build/three.module.js", "three.module.js"],
    ["build/three.core.js", "three.core.js"],
    ["examples/jsm/controls/OrbitControls.js", "addons/controls/OrbitControls.js"],
    ["LICENSE", "LICENSE"],
  ],
  uplot: [
    ["dist/uPlot.esm.js", "uPlot.esm.js"],
    ["dist/uPlot.min.css", "uPlot.min.css"],
    ["LICENSE", "LICENSE"],
  ],
};

for (const [name, files] of Object.entries(packages)) {
  const from = join(web, "node_modules", name);
  const to = join(web, "vendor", name);
  const { version } = JSON.parse(readFileSync(join(from, "package.json"), "utf8"));
  rmSync(to, { recursive: true, force: true });
  for (const [src, dst] of files) {
    mkdirSync(dirname(join(to, dst)), { recursive: true });
    copyFileSync(join(from, src), join(to, dst));
  }
  writeFileSync(join(to, "VERSION"), `${version}\n`);
  console.log(`vendored ${name} ${version} into ${to}`);
}
