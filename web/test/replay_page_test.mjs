// The replay page in a real browser (ctest replay_page_test; docs/replay.md). Flies a forest
// and a disaster trial with `arcnav fly`, opens each replay.html from file:// in headless
// Chromium (Debian's /usr/bin/chromium, driven by playwright-core) and checks that
//   - the page loads with no console error, no uncaught exception and no network request;
//   - moving the timeline (the slider, as a user drags it) moves the vehicle to where the
//     flight was then, and the round buttons and Play move the time;
//   - a screenshot is not blank: the 3-D view shows many colours, not only the background,
//     and changes when the vehicle moves.
// Usage: node replay_page_test.mjs --arcnav BIN --bundle replay.js --work DIR
//          [--screenshots DIR]   (also write the docs' screenshots there)
//          [--chromium PATH]     (default $CHROMIUM or /usr/bin/chromium)
import { spawnSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));

function args() {
  const a = { chromium: process.env.CHROMIUM || '/usr/bin/chromium' };
  const argv = process.argv.slice(2);
  for (let i = 0; i < argv.length; i += 2) {
    const key = argv[i].replace(/^--/, '');
    if (i + 1 >= argv.length) throw new Error(`--${key} needs a value`);
    a[key] = argv[i + 1];
  }
  for (const key of ['arcnav', 'bundle', 'work']) {
    if (!a[key])
      throw new Error(
        `missing --${key} (usage: see the top of ${path.basename(fileURLToPath(import.meta.url))})`,
      );
  }
  return a;
}

const failures = [];
function check(condition, what) {
  if (condition) {
    console.log(`  ok: ${what}`);
  } else {
    console.log(`  FAILED: ${what}`);
    failures.push(what);
  }
}

function fly(a, name, flags) {
  const out = path.join(a.work, name);
  fs.rmSync(out, { recursive: true, force: true });
  const t0 = Date.now();
  const r = spawnSync(a.arcnav, ['fly', ...flags, '--no-plot', '--out', out], {
    env: { ...process.env, ARCNAV_REPLAY_BUNDLE: a.bundle },
    encoding: 'utf8',
  });
  if (r.status !== 0)
    throw new Error(`arcnav fly ${flags.join(' ')} failed (${r.status}): ${r.stderr}`);
  const html = path.join(out, 'replay.html');
  if (!fs.existsSync(html)) throw new Error(`arcnav fly wrote no ${html}: ${r.stdout}${r.stderr}`);
  const line = r.stdout.split('\n').find((l) => l.startsWith('replay: ')) || '';
  console.log(
    `${name}: arcnav fly ${flags.join(' ')} in ${((Date.now() - t0) / 1000).toFixed(1)} s; ${line}`,
  );
  return html;
}

async function loadPlaywright() {
  try {
    return await import(
      pathToFileURL(path.join(here, '..', 'node_modules', 'playwright-core', 'index.mjs')).href
    );
  } catch (e) {
    throw new Error(
      `playwright-core is not installed in web/node_modules (run scripts/setup.sh): ${e.message}`,
    );
  }
}

async function decodePng(file) {
  const { PNG } = (
    await import(
      pathToFileURL(path.join(here, '..', 'node_modules', 'pngjs', 'lib', 'png.js')).href
    )
  ).default;
  return PNG.sync.read(fs.readFileSync(file));
}

// Statistics of the centre of a screenshot (the 3-D view, clear of the corner panels).
function centre(png) {
  const x0 = Math.floor(png.width * 0.3);
  const x1 = Math.floor(png.width * 0.7);
  const y0 = Math.floor(png.height * 0.3);
  const y1 = Math.floor(png.height * 0.75);
  const colours = new Set();
  let background = 0;
  let n = 0;
  const pixels = [];
  for (let y = y0; y < y1; ++y) {
    for (let x = x0; x < x1; ++x) {
      const i = 4 * (y * png.width + x);
      const [r, g, b] = [png.data[i], png.data[i + 1], png.data[i + 2]];
      colours.add(((r >> 3) << 10) | ((g >> 3) << 5) | (b >> 3));
      // The page's background, #dfe5ec.
      if (Math.abs(r - 0xdf) + Math.abs(g - 0xe5) + Math.abs(b - 0xec) < 12) ++background;
      pixels.push(r, g, b);
      ++n;
    }
  }
  return { colours: colours.size, backgroundFraction: background / n, pixels };
}

function differingFraction(a, b) {
  let d = 0;
  for (let i = 0; i < a.length; i += 3) {
    if (Math.abs(a[i] - b[i]) + Math.abs(a[i + 1] - b[i + 1]) + Math.abs(a[i + 2] - b[i + 2]) > 30)
      ++d;
  }
  return d / (a.length / 3);
}

// The flown position at time t from the flight's trajectory.csv (100 Hz), interpolated.
function flownAt(csv, t) {
  const rows = fs
    .readFileSync(csv, 'utf8')
    .trim()
    .split('\n')
    .slice(1)
    .map((l) => l.split(',').map(Number));
  let i = 0;
  while (i + 2 < rows.length && rows[i + 1][0] <= t) ++i;
  const [a, b] = [rows[i], rows[i + 1]];
  const s = Math.min(1, Math.max(0, (t - a[0]) / (b[0] - a[0])));
  return [1, 2, 3].map((c) => a[c] + s * (b[c] - a[c]));
}

async function testPage(browser, a, name, html, shots) {
  console.log(`${name}: ${html} (${(fs.statSync(html).size / 1e6).toFixed(2)} MB)`);
  const context = await browser.newContext({ viewport: { width: 960, height: 540 } });
  const page = await context.newPage();
  const errors = [];
  const requests = [];
  page.on('console', (m) => {
    if (m.type() === 'error') errors.push(`console.error: ${m.text()}`);
  });
  page.on('pageerror', (e) => errors.push(`uncaught: ${e.message}`));
  page.on('request', (r) => {
    const url = r.url();
    if (!url.startsWith('file:') && !url.startsWith('blob:') && !url.startsWith('data:'))
      requests.push(url);
  });
  const t0 = Date.now();
  await page.goto(pathToFileURL(html).href);
  await page.waitForFunction(
    () => window.arcnavReplay && (window.arcnavReplay.ready || window.arcnavReplay.error),
    null,
    {
      timeout: 120000,
    },
  );
  const loadS = (Date.now() - t0) / 1000;
  const state = await page.evaluate(() => ({
    error: window.arcnavReplay.error,
    duration: window.arcnavReplay.duration,
    rounds: window.arcnavReplay.rounds,
  }));
  check(
    state.error === null,
    `${name}: the page is ready in ${loadS.toFixed(1)} s (error: ${state.error})`,
  );
  if (state.error !== null) {
    await context.close();
    return;
  }
  await page.waitForTimeout(1500); // a settled first frame
  const before = path.join(a.work, `${name}_t0.png`);
  await page.screenshot({ path: before });
  const p0 = await page.evaluate(() => window.arcnavReplay.vehicle());

  // Drag the timeline to 60 % of the flight, as a user would.
  const target = Number((0.6 * state.duration).toFixed(2));
  await page.locator('#arcnav-slider').fill(String(target));
  const t1 = await page.evaluate(() => window.arcnavReplay.time());
  const p1 = await page.evaluate(() => window.arcnavReplay.vehicle());
  const moved = Math.hypot(p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]);
  check(
    Math.abs(t1 - target) < 0.02,
    `${name}: the slider sets the time (${t1.toFixed(2)} s for ${target.toFixed(2)} s)`,
  );
  check(moved > 1.0, `${name}: moving the timeline moves the vehicle (${moved.toFixed(2)} m)`);
  const flown = flownAt(path.join(path.dirname(html), 'trajectory.csv'), t1);
  const off = Math.hypot(p1[0] - flown[0], p1[1] - flown[1], p1[2] - flown[2]);
  check(
    off < 0.05,
    `${name}: the vehicle is where the flight was at ${t1.toFixed(2)} s ` +
      `(${(100 * off).toFixed(1)} cm off)`,
  );
  const shown = await page.locator('#arcnav-state-t').textContent();
  check(shown.startsWith(t1.toFixed(2)), `${name}: the panel shows the time (${shown})`);
  const k = await page.evaluate(() => window.arcnavReplay.round());
  await page.click('#arcnav-next');
  const k1 = await page.evaluate(() => window.arcnavReplay.round());
  check(
    k >= 0 && k1 === k + 1,
    `${name}: "round ▶" steps to the next round (${k} -> ${k1} of ${state.rounds})`,
  );
  await page.click('#arcnav-play');
  const tp0 = await page.evaluate(() => window.arcnavReplay.time());
  await page.waitForTimeout(800);
  await page.click('#arcnav-play');
  const tp1 = await page.evaluate(() => window.arcnavReplay.time());
  check(
    tp1 > tp0 + 0.1,
    `${name}: Play advances the time (${tp0.toFixed(2)} -> ${tp1.toFixed(2)} s)`,
  );
  await page.locator('#arcnav-slider').fill(String(target));
  await page.waitForTimeout(1500);
  const after = path.join(a.work, `${name}.png`);
  await page.screenshot({ path: after });

  const s0 = centre(await decodePng(before));
  const s1 = centre(await decodePng(after));
  check(s1.colours >= 40, `${name}: the screenshot has many colours (${s1.colours} in the centre)`);
  check(
    s1.backgroundFraction < 0.85,
    `${name}: the screenshot is not background ` +
      `(${(100 * s1.backgroundFraction).toFixed(0)} % background in the centre)`,
  );
  const diff = differingFraction(s0.pixels, s1.pixels);
  check(
    diff > 0.001,
    `${name}: the view changes with the time (${(100 * diff).toFixed(2)} % of the centre's pixels)`,
  );

  // The follow camera keeps the vehicle in view: centred on it.
  await page.selectOption('#arcnav-follow', 'chase');
  await page.waitForTimeout(1500);
  const chase = path.join(a.work, `${name}_chase.png`);
  await page.screenshot({ path: chase });
  const sc = centre(await decodePng(chase));
  check(
    sc.colours >= 40 && differingFraction(s1.pixels, sc.pixels) > 0.01,
    `${name}: the chase camera shows another view (${sc.colours} colours)`,
  );

  const closest = await page.locator('.arcnav-label-warn').textContent();
  check(
    /^closest -?\d+\.\d\d m at \d+\.\d s$/.test(closest),
    `${name}: the closest approach is marked ("${closest}")`,
  );
  check(
    errors.length === 0,
    `${name}: no console errors${errors.length ? ': ' + errors.join(' | ') : ''}`,
  );
  check(
    requests.length === 0,
    `${name}: no network requests${requests.length ? ': ' + requests.join(' ') : ''}`,
  );
  if (shots) {
    fs.mkdirSync(shots, { recursive: true });
    fs.copyFileSync(after, path.join(shots, `replay_${name}.png`));
    fs.copyFileSync(chase, path.join(shots, `replay_${name}_chase.png`));
  }
  await context.close();
}

// A flight that ends in a collision: the page marks it, and the end of the timeline puts the
// vehicle on the mark.
async function testCollision(browser, name, html) {
  console.log(`${name}: ${html} (${(fs.statSync(html).size / 1e6).toFixed(2)} MB)`);
  const context = await browser.newContext({ viewport: { width: 960, height: 540 } });
  const page = await context.newPage();
  const errors = [];
  page.on('console', (m) => {
    if (m.type() === 'error') errors.push(`console.error: ${m.text()}`);
  });
  page.on('pageerror', (e) => errors.push(`uncaught: ${e.message}`));
  await page.goto(pathToFileURL(html).href);
  await page.waitForFunction(
    () => window.arcnavReplay && (window.arcnavReplay.ready || window.arcnavReplay.error),
    null,
    { timeout: 120000 },
  );
  const state = await page.evaluate(() => ({
    error: window.arcnavReplay.error,
    duration: window.arcnavReplay.duration,
    collision: JSON.parse(document.getElementById('arcnav-replay-meta').textContent).collision,
  }));
  check(state.error === null && state.collision !== null, `${name}: ready, with a collision`);
  if (state.error === null && state.collision !== null) {
    const mark = await page.locator('.arcnav-label-bad').textContent();
    check(
      mark === `collision at ${state.collision.t_s.toFixed(2)} s`,
      `${name}: the collision is marked ("${mark}")`,
    );
    await page.keyboard.press('End');
    const p = await page.evaluate(() => window.arcnavReplay.vehicle());
    const c = state.collision.p_W;
    const off = Math.hypot(p[0] - c[0], p[1] - c[1], p[2] - c[2]);
    check(off < 0.01, `${name}: End puts the vehicle on the mark (${(100 * off).toFixed(1)} cm)`);
  }
  check(
    errors.length === 0,
    `${name}: no console errors${errors.length ? ': ' + errors.join(' | ') : ''}`,
  );
  await context.close();
}

async function main() {
  const a = args();
  const t0 = Date.now();
  if (!fs.existsSync(a.bundle)) {
    const why = fs.existsSync(`${a.bundle}.missing`)
      ? fs.readFileSync(`${a.bundle}.missing`, 'utf8').trim()
      : '';
    throw new Error(
      `no page script at ${a.bundle}${why ? ': ' + why : ''} (run scripts/setup.sh, then rebuild)`,
    );
  }
  if (!fs.existsSync(a.chromium))
    throw new Error(`no Chromium at ${a.chromium} (scripts/setup.sh installs Debian's chromium)`);
  fs.mkdirSync(a.work, { recursive: true });
  const pages = [
    [
      'forest',
      fly(a, 'forest', [
        '--scene',
        'forest',
        '--density',
        '0.075',
        '--speed',
        '3',
        '--seed',
        '1',
        '--pair',
        '0',
      ]),
    ],
    ['cave1', fly(a, 'cave1', ['--scene', 'cave1', '--speed', '3', '--seed', '1', '--pair', '0'])],
  ];
  // Florence, a baseline, runs into a wall of sewer6 (pair 0) after 35.7 s.
  const crash = fly(
    a,
    'collision',
    ['--scene', 'sewer6', '--pair', '0', '--planner', 'florence'],
  );
  const { chromium } = await loadPlaywright();
  const browser = await chromium.launch({
    executablePath: a.chromium,
    headless: true,
    // No sandbox (root), no GPU (SwiftShader renders WebGL), no background connections on a
    // closed network; playwright gives every launch a new, empty profile.
    args: [
      '--no-sandbox',
      '--disable-gpu',
      '--disable-quic',
      '--no-first-run',
      '--disable-background-networking',
      '--disable-component-update',
      '--disable-sync',
    ],
  });
  try {
    for (const [name, html] of pages) await testPage(browser, a, name, html, a.screenshots);
    await testCollision(browser, 'collision', crash);
  } finally {
    await browser.close();
  }
  console.log(
    `replay_page_test: ${failures.length} failures in ${((Date.now() - t0) / 1000).toFixed(1)} s`,
  );
  process.exit(failures.length === 0 ? 0 : 1);
}

main().catch((e) => {
  console.error(`replay_page_test: ${e.message}`);
  process.exit(1);
});
