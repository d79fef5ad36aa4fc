// palm's page (palm_foxglove's GET /) in headless Chromium, driven by playwright-core:
//   node page_client.mjs CHROMIUM URL_FILE LEAVER JOINER FROZEN SCREENSHOT.png
// Launches the browser, prints "ready", waits (bounded) for URL_FILE to hold the page's URL (the
// node set is started once the browser runs: a loaded host can take seconds to start it; the file
// is written whole, by a rename), loads the page, waits (bounded) until it is connected and draws
// fingers, until finger LEAVER is gone from its drawing and marked gone in its panel and alarms,
// finger JOINER has joined and every finger has its latency from the nodes' diagnostics; then
// freezes the drawing, takes a screenshot of the canvas and reads, from the screenshot's pixels,
// the colour at each finger's projected endpoint and at the canvas' corner; then writes
// URL_FILE.joined (the caller freezes finger FROZEN) and waits for FROZEN's deadline misses and
// alarm.
// Prints one JSON object (the checks are the caller's):
//   {"plain": {status, type, has_canvas}, "connected": bool, "seen": [ids], "after_leave": [ids],
//    "gone_row": {...}, "gone_alarm": bool, "after_join": [ids], "frozen": {misses, alarm},
//    "latency": {id: ms}, "misses": {id: n}, "alarms": [...],
//    "fingers": [{id, mode, endpoint, pixel: [x, y], expected, got}], "corner": [r, g, b],
//    "rates": {...}, "errors": [...], "rows": [ids in the panel not gone], "gone_rows": [ids]}
import { chromium } from "playwright-core";

import * as fs from "node:fs";

const [exe, urlFile, leaver, joiner, frozen, shot] = process.argv.slice(2);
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
    return f && f.endpoint && f.mode !== null; }, leaver, { timeout: 20000, polling: 200 });
  out.seen = await ids();
  out.stage = "leave";
  await page.waitForFunction((l) => !(l in window.palmState.fingers), leaver, { timeout: 60000, polling: 200 });
  out.after_leave = await ids();
  out.stage = "gone";
  // Its panel row stays, marked gone, with a gone alarm (the panel redraws once a second).
  await page.waitForFunction((l) => {
    const row = document.querySelector(`#fingers tr[data-finger="${l}"]`);
    return row && row.dataset.gone === "1" &&
      window.palmState.alarms.some((a) => a.finger === l && a.kind === "gone");
  }, leaver, { timeout: 20000, polling: 200 });
  out.gone_row = await page.evaluate((l) => {
    const row = document.querySelector(`#fingers tr[data-finger="${l}"]`);
    return { gone: row.dataset.gone, text: row.textContent };
  }, leaver);
  out.gone_alarm = true;
  out.stage = "join";
  await page.waitForFunction((j) => { const f = window.palmState.fingers[j];
    return f && f.endpoint && f.mode !== null; }, joiner, { timeout: 60000, polling: 200 });
  out.after_join = await ids();
  out.stage = "latency";
  // Every finger drawn has its latency from the diagnostics, shown in its row.
  await page.waitForFunction(() => {
    const S = window.palmState;
    return Object.keys(S.fingers).length > 0 && Object.keys(S.fingers).every((id) => {
      const td = document.querySelector(`#fingers tr[data-finger="${id}"] td[data-latency]`);
      return S.figures[id] && S.figures[id].latency_ms !== null && td && td.dataset.latency !== "";
    });
  }, null, { timeout: 20000, polling: 200 });
  out.stage = "screenshot";
  const drawn = await page.evaluate(() => {
    const S = window.palmState;
    S.frozen = true;
    S.render();
    return {
      fingers: Object.values(S.fingers).filter((f) => f.endpoint).map((f) => ({
        id: f.id, mode: f.mode, endpoint: f.endpoint, pixel: S.project(f.endpoint[0], f.endpoint[1]),
        expected: S.modeRgb(f.mode) })),
      rates: S.rates, errors: S.errors, scenes: S.scenes, states: S.states, diagnostics: S.diagnostics,
      latency: Object.fromEntries(Object.values(S.figures).map((f) => [f.id, f.latency_ms])),
      misses: Object.fromEntries(Object.values(S.figures).map((f) => [f.id, f.misses])),
      alarms: S.alarms,
      rows: [...document.querySelectorAll("#fingers tr[data-finger]")].filter((r) => r.dataset.gone === "0")
        .map((r) => r.dataset.finger).sort(),
      gone_rows: [...document.querySelectorAll("#fingers tr[data-finger]")].filter((r) => r.dataset.gone === "1")
        .map((r) => r.dataset.finger).sort(),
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
  Object.assign(out, drawn, { corner: got[got.length - 1] });
  fs.writeFileSync(urlFile + ".joined", "joined\n");
  out.stage = "deadline";
  // The caller freezes finger FROZEN: its streams' readers count deadline misses, which the nodes'
  // diagnostics carry to the page's row and alarms.
  await page.waitForFunction((z) => {
    const f = window.palmState.figures[z];
    const row = document.querySelector(`#fingers tr[data-finger="${z}"] td[data-misses]`);
    return f && f.misses > 0 && row && Number(row.dataset.misses) > 0 &&
      window.palmState.alarms.some((a) => a.finger === z && a.kind === "deadline");
  }, frozen, { timeout: 40000, polling: 200 });
  out.frozen = await page.evaluate((z) => ({ misses: window.palmState.figures[z].misses,
    alarm: window.palmState.alarms.find((a) => a.finger === z && a.kind === "deadline").text }), frozen);
  out.stage = "done";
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
