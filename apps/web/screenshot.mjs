// Screenshots of a `vertiport view` page for the README, taken in Debian's headless Chromium.
// Usage: node apps/web/screenshot.mjs PAGE.html OUT_DIR [NODE_MODULES_DIR]
// Writes OUT_DIR/view_report.png (table and figures) and OUT_DIR/view_replay.png (the replay of
// the first failure link, side by side with the paired run).
import { createRequire } from 'node:module';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { pathToFileURL } from 'node:url';

const [pagePath, outDir, modules = 'build/apps/web/node_modules'] = process.argv.slice(2);
const puppeteer = createRequire(path.join(path.resolve(modules), 'x.js'))('puppeteer-core');
const profile = fs.mkdtempSync(path.join(os.tmpdir(), 'vp-shot-'));
const browser = await puppeteer.launch({
  executablePath: process.env.VP_CHROMIUM || '/usr/bin/chromium', headless: true, userDataDir: profile,
  args: ['--headless=new', '--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
    '--disable-background-networking', '--disable-component-update', '--disable-sync', '--no-first-run'],
  defaultViewport: { width: 1500, height: 960 },
});
try {
  const page = await browser.newPage();
  await page.goto(pathToFileURL(path.resolve(pagePath)).href);
  await page.waitForSelector('body[data-ready="1"]');
  fs.mkdirSync(outDir, { recursive: true });
  await page.screenshot({ path: path.join(outDir, 'view_report.png'), clip: { x: 0, y: 0, width: 1500, height: 960 } });
  const link = await page.$(process.env.VP_SHOT_LINK || '#failure-list a');
  if (link) await link.click();
  const t = Number(process.env.VP_SHOT_STEP || -1);
  if (t >= 0) await page.evaluate((s) => window.vpTest.setStep(s), t);
  await new Promise((r) => setTimeout(r, 300));
  await (await page.$('#replay')).screenshot({ path: path.join(outDir, 'view_replay.png') });
} finally {
  await browser.close();
  fs.rmSync(profile, { recursive: true, force: true });
}
