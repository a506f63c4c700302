// Drives the page of `tetto view` in Debian's headless chromium (SwiftShader WebGL):
//   node viewer_check.cjs URL REF full    load, colourings, a click on REF
//   node viewer_check.cjs URL REF shape   the pixels of REF alone seen from 100 m above it
// Prints one JSON object; with SCREENSHOT=FILE also saves the first view (coloured by
// surface kind) as a PNG.
"use strict";
const { chromium } = require("playwright-core");

const VIEWPORT = { width: 1000, height: 700 };

// Hue (degrees) and saturation of an [r, g, b] pixel.
function hueSat([r, g, b]) {
  const max = Math.max(r, g, b), min = Math.min(r, g, b), d = max - min;
  if (d === 0) return [0, 0];
  let h;
  if (max === r) h = ((g - b) / d) % 6;
  else if (max === g) h = (b - r) / d + 2;
  else h = (r - g) / d + 4;
  return [(h * 60 + 360) % 360, d / max];
}

const near = (h, target, tol) => Math.min(Math.abs(h - target), 360 - Math.abs(h - target)) <= tol;

// Shares of the drawn (non-white) pixels: blue as LoD2.2's #2166ac (hue 211), and the
// roofs' terracotta (hue 7).
function shares(pixels) {
  const drawn = pixels.filter(([r, g, b]) => r + g + b < 740);
  const hs = drawn.map(hueSat);
  const share = (f) => (drawn.length ? hs.filter(f).length / drawn.length : 0);
  return {
    drawn: drawn.length / pixels.length,
    drawn_pixels: drawn.length,
    lod22_blue: share(([h, s]) => s > 0.35 && near(h, 211, 20)),
    roof_red: share(([h, s]) => s > 0.45 && near(h, 7, 15)),
  };
}

async function main() {
  const [url, ref, mode] = process.argv.slice(2);
  const browser = await chromium.launch({
    executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
    args: ["--enable-unsafe-swiftshader", "--use-angle=swiftshader", "--ignore-gpu-blocklist", "--no-sandbox"],
  });
  const page = await browser.newPage({ viewport: VIEWPORT });
  const errors = [];
  page.on("console", (m) => { if (m.type() === "error") errors.push(m.text()); });
  page.on("pageerror", (e) => errors.push(String(e)));
  await page.goto(url);
  await page.waitForFunction(() => window.tetto && "ready" in window.tetto, null, { timeout: 180000 });
  const ready = await page.evaluate(() => (window.tetto.ready ? true : window.tetto.error));
  const out = { ready, errors };
  if (ready === true && mode === "full") {
    const colouring = async (name) => shares(await page.evaluate(async (c) => {
      window.tetto.colour(c);
      await window.tetto.settled();
      return window.tetto.pixels(4);
    }, name));
    out.kind = await colouring("kind");
    if (process.env.SCREENSHOT) await page.screenshot({ path: process.env.SCREENSHOT });
    out.lod = await colouring("lod");
    await page.evaluate(async (r) => { window.tetto.colour("kind"); await window.tetto.search(r); }, ref);
    await page.mouse.click(VIEWPORT.width / 2, VIEWPORT.height / 2);
    out.clicked_ref = await page.evaluate(() => document.getElementById("info").dataset.ref || null);
    out.info = await page.evaluate(() => document.getElementById("info").innerText);
  } else if (ready === true && mode === "shape") {
    const px = await page.evaluate(async (r) => {
      window.tetto.colour("kind");
      // Only REF is shown, so every drawn pixel is its roof.
      window.tetto.tileset.style = new Cesium.Cesium3DTileStyle({ show: `\${ref} === '${r}'` });
      await window.tetto.search(r, 100);
      return window.tetto.pixels(1);
    }, ref);
    out.roof_pixels = shares(px).drawn_pixels;
  }
  console.log(JSON.stringify(out));
  await browser.close();
}

main().catch((e) => {
  console.error(`viewer_check: ${e.stack || e}`);
  process.exit(1);
});
