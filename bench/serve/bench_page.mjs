// Edit latency of the Model Validity Manager (docs/benchmarks.md): a
// parameter edit typed into the page of `semform serve` on the 100-rod
// standing model (bench/python/bench_session.py's), timed in the page from
// Enter to the updated violations and to the updated 3D scene; beside it the
// same edit as a bare API request, and the size of the glTF scene.
//
//   SEMFORM_WEB_DEPS=build/web-deps node bench/serve/bench_page.mjs build/apps/semform [EDITS]

import { spawn, execFileSync } from 'node:child_process';
import { mkdtempSync, writeFileSync } from 'node:fs';
import { createRequire } from 'node:module';
import os from 'node:os';
import path from 'node:path';

const [bin, editsArg] = process.argv.slice(2);
const edits = Number(editsArg || 21);
// The pause between edits (a person's pace); SEMFORM_BENCH_PAUSE_MS=0 for back-to-back edits.
const pauseMs = Number(process.env.SEMFORM_BENCH_PAUSE_MS ?? 400);
const here = path.dirname(new URL(import.meta.url).pathname);
const require = createRequire(`${path.resolve(process.env.SEMFORM_WEB_DEPS || 'build/web-deps')}/`);
const { chromium } = require('playwright-core');

const doc = execFileSync('/usr/bin/python3', ['-c', 'import json, bench_session; print(json.dumps(bench_session.standing()))'],
  { env: { ...process.env, PYTHONPATH: [path.join(here, '..', 'python'), path.resolve(path.dirname(bin), '..', 'python')].join(':') } }).toString();
const dir = mkdtempSync(path.join(os.tmpdir(), 'semform-bench-'));
const model = path.join(dir, 'standing.json');
writeFileSync(model, doc);

const server = spawn(bin, ['serve', model, '--port', '0'], { stdio: ['ignore', 'pipe', 'inherit'] });
const url = await new Promise((resolve, reject) => {
  let out = '';
  server.stdout.on('data', (d) => { out += d; const m = out.match(/^serving (\S+)\n/); if (m) resolve(m[1]); });
  server.on('exit', (c) => reject(new Error(`serve exited ${c}`)));
});
const median = (a) => { const s = [...a].sort((x, y) => x - y); return s[Math.floor(s.length / 2)]; };
const browser = await chromium.launch({ executablePath: process.env.SEMFORM_CHROMIUM || '/usr/bin/chromium',
  args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader'] });
try {
  const t0 = Date.now();
  const page = await browser.newPage({ viewport: { width: 1400, height: 860 } });
  await page.goto(url);
  await page.waitForSelector('body[data-scene-revision="0"]', { timeout: 120000 });
  const firstLoad = Date.now() - t0;
  const glb = await page.evaluate(async () => (await (await fetch('/api/scene.glb')).arrayBuffer()).byteLength);
  await page.click('.feature[data-feature-id="rod7"] .head');
  const input = 'input[data-feature="rod7"][data-param="height"]';
  const violations = [], scene = [];
  for (let k = 0; k < edits; ++k) {
    const rev = k + 1;
    await page.waitForTimeout(pauseMs); // a person's pause: the previous scene is drawn
    await page.fill(input, String(20 + (k % 2 ? 5 : 0) + 0.1 * k));
    await page.press(input, 'Enter');
    await page.waitForSelector(`body[data-scene-revision="${rev}"]`, { timeout: 60000 });
    violations.push(Number(await page.getAttribute('body', 'data-last-edit-violations-ms')));
    scene.push(Number(await page.getAttribute('body', 'data-last-edit-ms')));
    if (process.env.SEMFORM_BENCH_VERBOSE) console.log(await page.getAttribute('body', 'data-timing'));
  }
  // The same edit as a bare request (no page): the server's share.
  const bare = [];
  for (let k = 0; k < edits; ++k) {
    const s = performance.now();
    const r = await fetch(`${url}api/ops`, { method: 'POST', body: JSON.stringify([{ op: 'modify', feature: 'rod7', params: { height: 30 + (k % 2) } }]) });
    await r.json();
    bare.push(performance.now() - s);
  }
  console.log(JSON.stringify({
    features: 101, edits, pause_ms: pauseMs, first_load_ms: firstLoad, scene_glb_bytes: glb,
    edit_to_violations_ms_median: median(violations), edit_to_scene_ms_median: median(scene),
    api_ops_ms_median: +median(bare).toFixed(1),
  }, null, 1));
} finally {
  await browser.close();
  server.kill('SIGTERM');
}
