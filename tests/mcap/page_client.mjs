// palm's page (palm_foxglove's GET /) in headless Chromium, driven by playwright-core:
//   node page_client.mjs CHROMIUM URL_FILE LEAVER JOINER SCREENSHOT.png
// Launches the browser, prints "ready", waits (bounded) for URL_FILE to hold the page's URL (the
// node set is started once the browser runs: a loaded host can take seconds to start it; the file
// is written whole, by a rename), loads the page, waits (bounded) until it is connected and draws fingers, until finger LEAVER is
// gone from its state and finger JOINER has joined; then freezes the drawing, takes a screenshot of
// the canvas and reads, from the screenshot's pixels, the colour at each finger's projected
// endpoint and at the canvas' corner. Prints one JSON object (the checks are the caller's):
//   {"plain": {status, type, has_canvas}, "connected": bool, "seen": [ids], "after_leave": [ids],
//    "after_join": [ids], "fingers": [{id, mode, endpoint, pixel: [x, y], expected, got}],
//    "corner": [r, g, b], "rates": {...}, "errors": [...], "rows": [ids in the panel]}
import { chromium } from "playwright-core";

import * as fs from "node:fs";

const [exe, urlFile, leaver, joiner, shot] = process.argv.slice(2);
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
  const page = await browser.newPage({ viewport: { width: 1000, height: 700 }, deviceScaleFactor: 1 });
  out.console = [];
  page.on("console", (m) => { if (out.console.length < 20) out.console.push(m.text().slice(0, 300)); });
  page.on("websocket", (w) => { w.on("close", () => out.console.push("websocket closed"));
                                w.on("socketerror", (e) => out.console.push("websocket error " + e)); });
  out.stage = "load";
  const resp = await page.goto(url, { timeout: 15000 });
  out.plain = { status: resp.status(), type: resp.headers()["content-type"],
                has_canvas: (await page.locator("canvas#hand").count()) === 1 };
  out.stage = "connect";
  await page.waitForFunction(() => window.palmState && window.palmState.connected, null, { timeout: 20000 });
  out.connected = true;
  const ids = () => page.evaluate(() =>
    Object.values(window.palmState.fingers).filter((f) => f.endpoint && f.mode !== null).map((f) => f.id).sort());
  out.stage = "fingers";
  await page.waitForFunction((l) => { const f = window.palmState.fingers[l];
    return f && f.endpoint && f.mode !== null; }, leaver, { timeout: 20000 });
  out.seen = await ids();
  out.stage = "leave";
  await page.waitForFunction((l) => !(l in window.palmState.fingers), leaver, { timeout: 40000 });
  out.after_leave = await ids();
  out.stage = "join";
  await page.waitForFunction((j) => { const f = window.palmState.fingers[j];
    return f && f.endpoint && f.mode !== null; }, joiner, { timeout: 30000 });
  out.after_join = await ids();
  await page.waitForTimeout(1100);  // one panel refresh with the joined finger
  out.stage = "screenshot";
  const drawn = await page.evaluate(() => {
    const S = window.palmState;
    S.frozen = true;
    S.render();
    return {
      fingers: Object.values(S.fingers).filter((f) => f.endpoint).map((f) => ({
        id: f.id, mode: f.mode, endpoint: f.endpoint, pixel: S.project(f.endpoint[0], f.endpoint[1]),
        expected: S.modeRgb(f.mode) })),
      rates: S.rates, errors: S.errors, scenes: S.scenes, states: S.states,
      rows: [...document.querySelectorAll("#fingers tr")].map((r) => r.dataset.finger).sort(),
    };
  });
  const png = await page.locator("canvas#hand").screenshot({ path: shot });
  // The screenshot's pixels, decoded by a blank page of the same browser.
  const reader = await browser.newPage();
  const points = drawn.fingers.map((f) => f.pixel).concat([[2, 2]]);
  const got = await reader.evaluate(async ([b64, pts]) => {
    const img = new Image();
    img.src = "data:image/png;base64," + b64;
    await img.decode();
    const c = new OffscreenCanvas(img.width, img.height), g = c.getContext("2d");
    g.drawImage(img, 0, 0);
    return pts.map(([x, y]) => Array.from(g.getImageData(x, y, 1, 1).data.slice(0, 3)));
  }, [png.toString("base64"), points]);
  drawn.fingers.forEach((f, k) => { f.got = got[k]; });
  Object.assign(out, drawn, { corner: got[got.length - 1], stage: "done" });
} catch (e) {
  out.error = String(e && e.message || e).slice(0, 1500);
  out.errors_seen = await browser.contexts()[0]?.pages()[0]?.evaluate(() => window.palmState && {
    fingers: Object.keys(window.palmState.fingers), errors: window.palmState.errors,
    connected: window.palmState.connected }).catch(() => null);
} finally {
  await browser.close();
}
console.log(JSON.stringify(out));
process.exit(out.stage === "done" ? 0 : 1);
