// Copies the three.js files the UI loads from node_modules/three into vendor/three/, so the
// page works from `pirate serve` without npm and without internet access.
// Run `npm install && npm run vendor` in web/ after changing the version in package.json.
import { copyFileSync, mkdirSync, readFileSync, rmSync, writeFileSync } from "node:fs";
import { dirname, join } from "node:path";
import { fileURLToPath } from "node:url";

const web = join(dirname(fileURLToPath(import.meta.url)), "..");
const from = join(web, "node_modules", "three");
const to = join(web, "vendor", "three");
const files = [
  ["build/three.module.js", "three.module.js"],
  ["build/three.core.js", "three.core.js"],
  ["examples/jsm/controls/OrbitControls.js", "addons/controls/OrbitControls.js"],
  ["LICENSE", "LICENSE"],
];

const { version } = JSON.parse(readFileSync(join(from, "package.json"), "utf8"));
rmSync(to, { recursive: true, force: true });
for (const [src, dst] of files) {
  mkdirSync(dirname(join(to, dst)), { recursive: true });
  copyFileSync(join(from, src), join(to, dst));
}
writeFileSync(join(to, "VERSION"), `${version}\n`);
console.log(`vendored three ${version} into ${to}`);
