// Browser test of the Model Validity Manager (SERVE.md): real headless
// Chromium (Debian's) driven by playwright-core, against a `semform serve`
// started here on a free port. Writes a screenshot of every state to the
// output folder for a person to look at.
//
//   node test_page.mjs SEMFORM_BIN MODEL OUT_DIR   (SEMFORM_WEB_DEPS: the build's web-deps folder)

import { spawn } from 'node:child_process';
import { mkdirSync, readdirSync } from 'node:fs';
import { createRequire } from 'node:module';
import assert from 'node:assert/strict';
import path from 'node:path';

const [bin, model, outDir] = process.argv.slice(2);
const require = createRequire(`${path.resolve(process.env.SEMFORM_WEB_DEPS)}/`);
const { chromium } = require('playwright-core');
mkdirSync(outDir, { recursive: true });

function startServer(file = model) {
  const p = spawn(bin, ['serve', file, '--port', '0'], { stdio: ['ignore', 'pipe', 'inherit'] });
  return new Promise((resolve, reject) => {
    let out = '';
    p.stdout.on('data', (d) => {
      out += d;
      const m = out.match(/^serving (http:\/\/\S+)\n/);
      if (m) resolve({ p, url: m[1] });
    });
    p.on('exit', (code) => reject(new Error(`semform serve exited with ${code} before serving`)));
  });
}

// The view's lit pixels (the model against the dark background): all of
// them, and those on the canvas's outer two-pixel frame (the model clipped).
const litPixels = (page) => page.evaluate(() => {
  const c = document.querySelector('canvas[data-canvas]');
  const o = document.createElement('canvas');
  o.width = c.width; o.height = c.height;
  const g = o.getContext('2d');
  g.drawImage(c, 0, 0);
  const d = g.getImageData(0, 0, o.width, o.height).data;
  let all = 0, frame = 0;
  for (let y = 0; y < o.height; ++y)
    for (let x = 0; x < o.width; ++x) {
      const i = 4 * (y * o.width + x);
      if (d[i] + d[i + 1] + d[i + 2] <= 60) continue;
      ++all;
      if (x < 2 || y < 2 || x >= o.width - 2 || y >= o.height - 2) ++frame;
    }
  return { share: all / (o.width * o.height), frame };
});
const litShare = async (page) => (await litPixels(page)).share;
const litOnFrame = async (page) => (await litPixels(page)).frame;

const step = async (name, fn) => {
  process.stdout.write(`- ${name}… `);
  await fn();
  console.log('ok');
};

const { p: server, url } = await startServer();
const browser = await chromium.launch({
  executablePath: process.env.SEMFORM_CHROMIUM || '/usr/bin/chromium',
  args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--ignore-gpu-blocklist'],
});
const problems = [];
try {
  const page = await browser.newPage({ viewport: { width: 1400, height: 860 } });
  page.on('console', (m) => { if (m.type() === 'error' || m.type() === 'warning') problems.push(`console ${m.type()}: ${m.text()}`); });
  page.on('pageerror', (e) => problems.push(`page error: ${e.message}`));
  page.on('requestfailed', (r) => problems.push(`request failed: ${r.url()}`));
  page.on('response', (r) => { if (r.status() >= 400) problems.push(`HTTP ${r.status()}: ${r.url()}`); });

  const depth = 'input[data-feature="hole"][data-param="depth"]';
  await step('the page loads and draws the model', async () => {
    await page.goto(url);
    await page.waitForSelector('body[data-scene-revision="0"]', { timeout: 30000 });
    await page.waitForSelector(depth);
    await page.waitForTimeout(500); // a few frames
    // The canvas holds the model: a good share of its pixels are lit.
    const lit = await litShare(page);
    assert.ok(lit > 0.05, `only ${(lit * 100).toFixed(1)} % of the canvas is drawn`);
    assert.equal(await litOnFrame(page), 0, 'the first view frames the whole model');
    assert.equal(await page.getAttribute('#validity', 'data-state'), 'valid');
    assert.equal(await page.getAttribute('#revision', 'data-revision'), '0');
    await page.screenshot({ path: `${outDir}/01-loaded.png` });
  });

  await step('the part is drawn as made, the voids on their toggle', async () => {
    // The hole is a hole in the boss's top at first; the Voids button draws its volume.
    const voids = () => page.getAttribute('body', 'data-voids');
    assert.match(await voids(), /^0\/[1-9]\d*$/);
    const total = (await voids()).split('/')[1];
    // The legend lists what is drawn: the hole's own cells only with its volume.
    const lists = async () => Number(await page.getAttribute('#legend', 'data-lists'));
    const onPart = await lists();
    await page.click('[data-action=toggle-voids]');
    assert.equal(await voids(), `${total}/${total}`);
    assert.ok((await lists()) > onPart, 'the voids add their lists to the legend');
    await page.click('[data-action=toggle-voids]');
    assert.equal(await voids(), `0/${total}`);
    assert.equal(await lists(), onPart);
  });

  await step('a hole deepened through the part shows a transmutation with its hints', async () => {
    await page.fill(depth, '40');
    await page.press(depth, 'Enter');
    const v = await page.waitForSelector('[data-violation][data-kind="transmutation"][data-feature="hole"]', { timeout: 30000 });
    const hints = await v.$$eval('button[data-hint]', (bs) => bs.map((b) => b.dataset.hint));
    assert.ok(hints.includes('set_parameter') && hints.includes('replace_class'), `hints: ${hints}`);
    assert.equal(await page.getAttribute('#revision', 'data-revision'), '0', 'a refused edit leaves the revision');
    await page.screenshot({ path: `${outDir}/02-refused.png` });
  });

  await step('the interval hint makes the model valid', async () => {
    await page.click('[data-violation][data-kind="transmutation"] button[data-hint="set_parameter"]');
    await page.waitForSelector('#revision[data-revision="1"]', { timeout: 30000 });
    await page.waitForSelector('#validity[data-state="valid"]');
    assert.equal(await page.locator('[data-violation]').count(), 0);
    const d = Number(await page.inputValue(depth));
    assert.ok(d > 12 && d < 40, `depth after the hint: ${d}`);
    await page.waitForSelector('body[data-scene-revision="1"]', { timeout: 30000 });
    await page.screenshot({ path: `${outDir}/03-fixed.png` });
  });

  await step('undo restores the previous state', async () => {
    await page.click('[data-action="undo"]');
    await page.waitForSelector('#revision[data-revision="0"]', { timeout: 30000 });
    assert.equal(Number(await page.inputValue(depth)), 12);
    await page.waitForSelector('body[data-scene-revision="0"]', { timeout: 30000 });
    await page.click('[data-action="redo"]');
    await page.waitForSelector('#revision[data-revision="1"]', { timeout: 30000 });
    await page.click('[data-action="undo"]');
    await page.waitForSelector('#revision[data-revision="0"]', { timeout: 30000 });
    await page.screenshot({ path: `${outDir}/04-undone.png` });
  });

  await step('the clearance check lists the boss standing on the base as a contact', async () => {
    await page.fill('#gap', '1');
    await page.click('[data-action="gaps"]');
    const c = await page.waitForSelector('[data-gap="contact"][data-features="base boss"]', { timeout: 30000 });
    const text = await c.textContent();
    assert.ok(/base\.top/.test(text) && /boss\.bottom/.test(text), `contact row: ${text}`);
    assert.equal(await page.getAttribute('body', 'data-gaps-revision'), '0');
    assert.equal(await page.locator('[data-gap="clearance"]').count(), 0, 'nothing else is within 1 mm');
    await page.screenshot({ path: `${outDir}/04b-clearance.png` });
  });

  await step('the class editor validates a class and plots its failure rate', async () => {
    await page.click('.tab[data-tab="classes"]');
    await page.click('[data-class="BlindHole"] .head');
    await page.fill('#class-editor input[data-field="samples"]', '24');
    await page.click('[data-action="validate-class"]');
    await page.waitForSelector('[data-validation="BlindHole"]', { timeout: 60000 });
    assert.equal(await page.locator('[data-plot]').count(), 2);
    await page.screenshot({ path: `${outDir}/05-class-editor.png` });
  });

  // Every example model opens and is drawn, with its violations listed.
  const examples = path.dirname(model);
  for (const name of readdirSync(examples).filter((f) => f.endsWith('.json') && !f.endsWith('_edits.json')).sort()) {
    await step(`the example ${name} opens and is drawn`, async () => {
      const { p: other, url: otherUrl } = await startServer(path.join(examples, name));
      try {
        const view = await browser.newPage({ viewport: { width: 1200, height: 760 } });
        view.on('console', (m) => { if (m.type() === 'error') problems.push(`${name}: console error: ${m.text()}`); });
        view.on('pageerror', (e) => problems.push(`${name}: page error: ${e.message}`));
        await view.goto(otherUrl);
        await view.waitForSelector('body[data-scene-revision="0"]', { timeout: 60000 });
        await view.waitForSelector('#validity:not([data-state="pending"])');
        await view.waitForTimeout(300);
        const lit = await litShare(view);
        assert.ok(lit > 0.03, `${name}: only ${(lit * 100).toFixed(1)} % of the canvas is drawn`);
        assert.equal(await litOnFrame(view), 0, `${name}: the first view frames the whole model`);
        const features = await view.locator('.feature[data-feature-id]').count();
        assert.ok(features >= 2, `${name}: ${features} features in the tree`);
        await view.screenshot({ path: `${outDir}/example-${name.replace('.json', '')}.png` });
        await view.close();
      } finally {
        other.kill('SIGTERM');
      }
    });
  }
  assert.deepEqual(problems, [], problems.join('\n'));
} catch (e) {
  if (problems.length) console.error(`\nwhat the page reported:\n${problems.join('\n')}`);
  throw e;
} finally {
  await browser.close();
  server.kill('SIGTERM');
}
console.log(`screenshots in ${outDir}`);
