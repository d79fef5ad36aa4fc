// palm's page (palm_foxglove's GET /) in headless Chromium, driven by playwright-core:
//   node page_client.mjs CHROMIUM URL_FILE LEAVER JOINER FROZEN SCREENSHOT.png
// Launches the browser, prints "ready", waits (bounded) for URL_FILE to hold the page's URL (the
// node set is started once the browser runs: a loaded host can take seconds to start it; the file
// is written whole, by a rename), loads the page and, each wait bounded:
//   1. waits until it is connected and draws three fingers, LEAVER and FROZEN among them, and not
//      JOINER; writes URL_FILE.seen (the caller then starts finger JOINER);
//   2. waits until JOINER is drawn and every finger has its latency from the nodes' diagnostics;
//      freezes the drawing, takes a screenshot of the canvas and reads, from the screenshot's
//      pixels, the colour at each finger's projected endpoint and at the canvas' corner; writes
//      URL_FILE.shot (the caller then freezes finger FROZEN);
//   3. waits for FROZEN's deadline misses, grown more than any other finger's since the
//      screenshot, and its alarm; writes URL_FILE.frozen (the caller then stops finger LEAVER);
//   4. waits until LEAVER is gone from the drawing and marked gone in the panel and the alarms.
// Prints one JSON object (the checks are the caller's):
//   {"plain": {status, type, has_canvas}, "connected": bool, "seen": [ids], "after_join": [ids],
//    "frozen": {misses, alarm, grown: {id: n}}, "after_leave": [ids], "gone_row": {...},
//    "gone_alarm": bool, "latency": {id: ms}, "misses": {id: n}, "alarms": [...],
//    "fingers": [{id, mode, endpoint, pixel: [x, y], expected, got}], "corner": [r, g, b],
//    "shot_size": [w, h] (the screenshot's pixels), "canvas_size": [w, h] (the canvas'),
//    "view": {cx, cy, scale}, "object_centre": [x, y], "rates": {...}, "errors": [...],
//    "rows": [ids in the panel not gone], "gone_rows": [ids], "times": {stage: ms since start}}
import { chromium } from "playwright-core";

import * as fs from "node:fs";

const [exe, urlFile, leaver, joiner, frozen, shot] = process.argv.slice(2);
const out = { stage: "launch", times: {} };
const began = Date.now();
// Each stage's start, in ms since the client started (where a slow run spends its time).
const stage = (name) => { out.stage = name; out.times[name] = Date.now() - began; };
const browser = await chromium.launch({
  executablePath: exe,
  args: ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking"],
});
try {
  console.log("ready");
  stage("url");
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
  stage("load");
  const resp = await page.goto(url, { timeout: 60000 });
  out.plain = { status: resp.status(), type: resp.headers()["content-type"],
                has_canvas: (await page.locator("canvas#hand").count()) === 1 };
  stage("connect");
  await page.waitForFunction(() => window.palmState && window.palmState.connected, null, { timeout: 60000 });
  out.connected = true;
  const ids = () => page.evaluate(() =>
    Object.values(window.palmState.fingers).filter((f) => f.endpoint && f.mode !== null).map((f) => f.id).sort());
  stage("fingers");
  await page.waitForFunction(([l, z]) => {
    const drawn = Object.values(window.palmState.fingers).filter((f) => f.endpoint && f.mode !== null);
    return drawn.length >= 3 && [l, z].every((id) => drawn.some((f) => f.id === id));
  }, [leaver, frozen], { timeout: 60000, polling: 200 });
  out.seen = await ids();
  fs.writeFileSync(urlFile + ".seen", "seen\n");
  stage("join");
  await page.waitForFunction((j) => { const f = window.palmState.fingers[j];
    return f && f.endpoint && f.mode !== null; }, joiner, { timeout: 60000, polling: 200 });
  out.after_join = await ids();
  stage("latency");
  // Every finger drawn has its latency from the diagnostics, shown in its row.
  await page.waitForFunction(() => {
    const S = window.palmState;
    return Object.keys(S.fingers).length > 0 && Object.keys(S.fingers).every((id) => {
      const td = document.querySelector(`#fingers tr[data-finger="${id}"] td[data-latency]`);
      return S.figures[id] && S.figures[id].latency_ms !== null && td && td.dataset.latency !== "";
    });
  }, null, { timeout: 40000, polling: 200 });
  stage("screenshot");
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
      view: S.view, time_ns: S.time_ns, object_centre: S.object && S.object.centre,
    };
  });
  const png = await page.locator("canvas#hand").screenshot({ path: shot, timeout: 60000 });
  await page.evaluate(() => { window.palmState.frozen = false; });
  stage("pixels");
  // The screenshot's pixels, decoded by a blank page of the same browser.
  const reader = await browser.newPage();
  const points = drawn.fingers.map((f) => f.pixel).concat([[2, 2]]);
  const got = await reader.evaluate(async ([b64, pts]) => {
    const img = new Image();
    img.src = "data:image/png;base64," + b64;
    await img.decode();
    const c = new OffscreenCanvas(img.width, img.height), g = c.getContext("2d");
    g.drawImage(img, 0, 0);
    return {size: [img.width, img.height],
            rgb: pts.map(([x, y]) => Array.from(g.getImageData(x, y, 1, 1).data.slice(0, 3)))};
  }, [png.toString("base64"), points]);
  await reader.close();
  drawn.fingers.forEach((f, k) => { f.got = got.rgb[k]; });
  Object.assign(out, drawn, { corner: got.rgb[got.rgb.length - 1], shot_size: got.size,
                              canvas_size: await page.evaluate(() => { const c = document.getElementById("hand");
                                return [c.width, c.height]; }) });
  fs.writeFileSync(urlFile + ".shot", "shot\n");
  stage("deadline");
  // The caller freezes finger FROZEN: its streams' readers count deadline misses, which the nodes'
  // diagnostics carry to the page's row and alarms. A loaded host makes every finger miss some
  // deadlines at once; the freeze is told from that by FROZEN's misses outgrowing every other
  // finger's since the screenshot by at least MARGIN.
  const MARGIN = 20;  // page_test.py's
  await page.waitForFunction(([z, base, margin]) => {
    const S = window.palmState, f = S.figures[z];
    const row = document.querySelector(`#fingers tr[data-finger="${z}"] td[data-misses]`);
    if (!f || !row || Number(row.dataset.misses) !== f.misses) return false;
    const grown = (g) => g.misses - (base[g.id] || 0);
    const others = Object.values(S.figures).filter((g) => g.id !== z && !g.gone).map(grown);
    return grown(f) >= Math.max(0, ...others) + margin &&
      S.alarms.some((a) => a.finger === z && a.kind === "deadline");
  }, [frozen, drawn.misses, MARGIN], { timeout: 40000, polling: 200 });
  out.frozen = await page.evaluate(([z, base]) => {
    const S = window.palmState;
    return { misses: S.figures[z].misses, alarm: S.alarms.find((a) => a.finger === z && a.kind === "deadline").text,
             grown: Object.fromEntries(Object.values(S.figures).map((g) => [g.id, g.misses - (base[g.id] || 0)])) };
  }, [frozen, drawn.misses]);
  fs.writeFileSync(urlFile + ".frozen", "frozen\n");
  stage("leave");
  await page.waitForFunction((l) => !(l in window.palmState.fingers), leaver, { timeout: 60000, polling: 200 });
  out.after_leave = await ids();
  stage("gone");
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
  Object.assign(out, await page.evaluate(() => ({
    alarms: window.palmState.alarms, errors: window.palmState.errors,
    rows: [...document.querySelectorAll("#fingers tr[data-finger]")].filter((r) => r.dataset.gone === "0")
      .map((r) => r.dataset.finger).sort(),
    gone_rows: [...document.querySelectorAll("#fingers tr[data-finger]")].filter((r) => r.dataset.gone === "1")
      .map((r) => r.dataset.finger).sort(),
  })));
  stage("done");
} catch (e) {
  out.error = String(e && e.message || e).slice(0, 1500);
  out.errors_seen = await browser.contexts()[0]?.pages()[0]?.evaluate(() => window.palmState && {
    fingers: Object.keys(window.palmState.fingers), errors: window.palmState.errors,
    connected: window.palmState.connected, alarms: window.palmState.alarms, rates: window.palmState.rates,
    figures: window.palmState.figures }).catch(() => null);
} finally {
  await browser.close();
}
console.log(JSON.stringify(out));
process.exit(out.stage === "done" ? 0 : 1);
