// Loads the page of `rmc view` in Debian's headless Chromium (playwright-core, no browser download) and checks
// that it loads, updates and draws: frames arrive over server-sent events, the step advances, every plot has
// drawn points, the services and the supervisor state are shown. Saves a screenshot.
//   node view_page.mjs URL SCREENSHOT.png USER_DATA_DIR
import { chromium } from "playwright-core";

const [url, screenshot, userData] = process.argv.slice(2);
const failures = [];
const check = (ok, what) => { console.error(`${ok ? "ok" : "FAILED"}: ${what}`); if (!ok) failures.push(what); };
const context = await chromium.launchPersistentContext(userData, {
  executablePath: "/usr/bin/chromium",
  headless: true,
  args: ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync"],
  viewport: { width: 1400, height: 1000 },
});
const page = context.pages()[0] ?? await context.newPage();
const errors = [];
page.on("pageerror", (e) => errors.push(String(e)));
const external = [];
page.on("request", (r) => { if (!r.url().startsWith(url.replace(/\/$/, ""))) external.push(r.url()); });
await page.goto(url, { waitUntil: "load" });
await page.waitForFunction(() => window.rmcView && window.rmcView.received > 5 && window.rmcView.lastStep !== null,
                           null, { timeout: 20000 });
const first = await page.evaluate(() => ({ step: window.rmcView.lastStep, received: window.rmcView.received }));
await page.waitForTimeout(4000);
const later = await page.evaluate(() => ({
  step: window.rmcView.lastStep, received: window.rmcView.received,
  joints: window.rmcView.config.joints.length,
  drawn: [...document.querySelectorAll("canvas")].map((c) => Number(c.dataset.drawn || 0)),
  supervisor: document.getElementById("supervisor").textContent,
  services: document.querySelectorAll("#services tr").length - 1,
  rate: Number(document.getElementById("rate").textContent),
}));
check(later.received - first.received >= 60, `frames keep arriving (${later.received - first.received} in 4 s, expected about 120)`);
check(later.step > first.step, `the step advances (${first.step} -> ${later.step})`);
check(later.joints === 7, `7 joints configured (${later.joints})`);
check(later.drawn.length === 2 * later.joints + 1 && later.drawn.every((n) => n > 0),
      `every plot has drawn points (${later.drawn.join(",")})`);
check(later.supervisor === "ACTIVE", `supervisor state shown (${later.supervisor})`);
check(later.services >= 4, `${later.services} services listed`);
check(later.rate > 500, `joint_state rate shown (${later.rate} Hz)`);
check(errors.length === 0, `no page errors (${errors.join("; ")})`);
check(external.length === 0, `no request leaves the server (${external.join(", ")})`);
await page.screenshot({ path: screenshot, fullPage: true });
await context.close();
console.log(JSON.stringify(later));
process.exit(failures.length ? 1 : 0);
