// The browser half of deploy/live_view_shots.py: palm's page in headless Chromium (playwright-core).
//   node page_screenshot.mjs CHROMIUM URL_FILE OUT.png GONE
// Launches the browser, prints "ready", waits (bounded) for URL_FILE to hold the page's URL (written
// whole, by a rename), loads the page, waits (bounded) until finger GONE is marked gone in the panel
// and every finger drawn has its latency from the nodes' diagnostics, then takes a screenshot of the
// whole page into OUT.png. Prints one JSON object: {"fingers": [ids drawn], "alarms": [...],
// "time_ns": the server's time (the world's clock) at the screenshot}.
import { chromium } from "playwright-core";

import * as fs from "node:fs";

const [exe, urlFile, shot, gone] = process.argv.slice(2);
const out = { stage: "launch" };
const browser = await chromium.launch({
  executablePath: exe,
  args: ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking"],
});
try {
  console.log("ready");
  out.stage = "url";
  let url = null;
  for (const end = Date.now() + 90000; !url && Date.now() < end;) {
    if (fs.existsSync(urlFile)) url = fs.readFileSync(urlFile, "utf8").trim();
    else await new Promise((r) => setTimeout(r, 50));
  }
  if (!url) throw new Error(`no URL in ${urlFile} within 90 s`);
  const page = await browser.newPage({ viewport: { width: 1200, height: 660 }, deviceScaleFactor: 1 });
  out.stage = "load";
  await page.goto(url, { timeout: 60000 });
  out.stage = "gone";
  await page.waitForFunction((g) => {
    const S = window.palmState;
    const row = document.querySelector(`#fingers tr[data-finger="${g}"]`);
    return S && S.connected && row && row.dataset.gone === "1" && Object.keys(S.fingers).length > 0 &&
      Object.keys(S.fingers).every((id) => S.figures[id] && S.figures[id].latency_ms !== null);
  }, gone, { timeout: 60000 });
  await page.waitForTimeout(1100);  // one more panel refresh, with every figure in it
  out.stage = "screenshot";
  await page.screenshot({ path: shot, fullPage: true });
  Object.assign(out, await page.evaluate(() => ({
    fingers: Object.keys(window.palmState.fingers).sort(), alarms: window.palmState.alarms,
    time_ns: window.palmState.time_ns })));
  out.stage = "done";
} catch (e) {
  out.error = String(e && e.message || e).slice(0, 1500);
} finally {
  await browser.close();
}
console.log(JSON.stringify(out));
process.exit(out.stage === "done" ? 0 : 1);
