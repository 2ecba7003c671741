// The study's trial page against the issue-22 bug (docs/study.md, "What a participant sees"): a
// participant used the player's controls (Blind, Swap) and the label "A" ended up on the figure the
// server had sent as B, so the vote went to the condition they had not chosen.
//
// Participants take the whole study in headless Chromium. On every trial the test clicks every
// control the page offers (whatever it finds, known or not), presses the player's keys, drags and
// double-clicks the figures, reloads, in an order shuffled per trial (seeded), and after each act
// checks which track each label shows, three ways: the player's own view → track mapping
// (`player.shown()`), the labels as laid out on the screen, and the drawn poses, each identified
// by comparing it with the condition-named tracks of the study's `dances/<id>.player.json`. Then
// it votes (in several ways, a double click among them) and checks the database
// (`keypose study results --csv`): the stored condition_a, choice and chosen_condition are those
// of the figures drawn under the labels. Also: the controls are exactly the allowed ones (no Blind,
// Swap, Labels, keypose buttons), the trial's player data has no keypose times and nothing that
// differs between the conditions but their motion, both reconstructions are drawn in one colour
// (pixels), typing in the comment moves no figure, and a page whose player draws the tracks
// under the wrong labels has its vote refused (409) with nothing stored, then answers again.
//
// Usage: node study_controls.test.mjs --cli KEYPOSE --study STUDY.json --db VOTES.sqlite
//          [--seed N] [--participants P]
//        node study_controls.test.mjs --why-not  (prints why it cannot run, or nothing)
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import { mkdtempSync, readFileSync, rmSync } from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { launch, whyNoBrowser } from './lib/browser.mjs';
import { serveStudy } from './lib/study_server.mjs';

if (process.argv[2] === '--why-not') {
  const why = whyNoBrowser();
  if (why) process.stdout.write(why + '\n');
  process.exit(0);
}
const args = { seed: '1', participants: '2' };
for (let i = 2; i + 1 < process.argv.length; i += 2) args[process.argv[i].replace(/^--/, '')] = process.argv[i + 1];
for (const k of ['cli', 'study', 'db']) {
  if (!args[k]) throw new Error('usage: study_controls.test.mjs --cli KEYPOSE --study STUDY.json --db VOTES.sqlite [--seed N] [--participants P]');
}

// Tolerances, with their reasons.
// The test recomputes a drawn point from the same float32/int16 data with the same double
// arithmetic as the player: equal but for the order of operations, far below a micrometre.
const kSamePoseM = 1e-9;
// Two tracks count as different figures at a moment when some point differs by more than this
// (a millimetre, the encoding's resolution): else the drawn pose could not tell them apart.
const kDistinctPoseM = 1e-3;
// The controls a trial page may offer. Anything else must be audited first (docs/study.md).
const kAllowedControls = [
  'button[data-action=play]', 'button[data-action=step-back]', 'button[data-action=step-forward]',
  'input[data-action=scrub]', 'input[data-action=speed]', 'canvas', 'canvas', 'canvas',
  'button[data-choice=A]', 'button[data-choice=B]', 'select#study-confidence', 'textarea#study-comment',
  'button#study-submit',
];
const kLockedColour = [71, 85, 105];     // #475569: both reconstructions (player.js LOCKED_COLOUR)
const kOriginalColour = [31, 41, 55];    // #1f2937: the original

// ---- the study's own tracks, by condition --------------------------------------------------------

function decodeB64(value) {
  const m = /^b64:(f32|i16):(.*)$/s.exec(value);
  assert.ok(m, `not a b64 array: ${String(value).slice(0, 30)}`);
  const bytes = new Uint8Array(Buffer.from(m[2], 'base64'));  // a copy: aligned
  return m[1] === 'f32' ? new Float32Array(bytes.buffer) : new Int16Array(bytes.buffer);
}

const study = JSON.parse(readFileSync(args.study, 'utf8'));
const studyDir = path.dirname(path.resolve(args.study));
const dances = study.dances.map((d) => {
  const p = JSON.parse(readFileSync(path.join(studyDir, d.player), 'utf8'));
  const tracks = {};
  for (const t of p.tracks) {
    tracks[t.id] = { originText: t.origin, offsetsText: t.offsets_mm, origin: decodeB64(t.origin), offsets: decodeB64(t.offsets_mm) };
  }
  return { id: d.id, frames: p.frames, points: p.points, tracks };
});
const conditions = study.conditions;

// The pose of `track` at frame0 · (1 − w) + frame1 · w, as player.js draws it (NaN: not drawn).
function poseOf(dance, track, f0, f1, a) {
  const N = dance.points;
  const o = track.origin;
  const off = track.offsets;
  const out = new Float64Array(N * 3).fill(NaN);
  const ok0 = Number.isFinite(o[f0 * 3] + o[f0 * 3 + 1] + o[f0 * 3 + 2]);
  const ok1 = Number.isFinite(o[f1 * 3] + o[f1 * 3 + 1] + o[f1 * 3 + 2]);
  for (let p = 0; p < N; p++) {
    const b0 = (f0 * N + p) * 3;
    const b1 = (f1 * N + p) * 3;
    const m0 = !ok0 || off[b0] === -32768;
    const m1 = !ok1 || off[b1] === -32768;
    for (let k = 0; k < 3; k++) {
      let v = NaN;
      if (!m0 && !m1) v = (o[f0 * 3 + k] + off[b0 + k] / 1000) * (1 - a) + (o[f1 * 3 + k] + off[b1 + k] / 1000) * a;
      else if (!m0 && a < 0.5) v = o[f0 * 3 + k] + off[b0 + k] / 1000;
      else if (!m1 && a >= 0.5) v = o[f1 * 3 + k] + off[b1 + k] / 1000;
      out[p * 3 + k] = v;
    }
  }
  return out;
}

// The largest distance of a drawn point from the candidate's (Infinity when the candidate has no
// point where one was drawn); null when fewer than half the points were drawn.
function poseDistance(drawn, expected) {
  let worst = 0;
  let finite = 0;
  for (let i = 0; i < drawn.length; i++) {
    if (!Number.isFinite(drawn[i])) continue;
    finite++;
    if (!Number.isFinite(expected[i])) return Infinity;
    worst = Math.max(worst, Math.abs(drawn[i] - expected[i]));
  }
  return finite * 2 < drawn.length ? null : worst;
}

// Which dance and track a view drew: the one track (of any dance) whose pose at the view's
// moment is the drawn pose, the others of its dance clearly different.
function identify(view) {
  assert.ok(view.pose && view.pose_at, `a view has drawn nothing yet: ${JSON.stringify(view.pose_at)}`);
  const { frame0: f0, frame1: f1, weight: a } = view.pose_at;
  const matches = [];
  const near = [];
  for (const d of dances) {
    if (f1 >= d.frames || view.pose.length !== d.points * 3) continue;
    for (const [id, t] of Object.entries(d.tracks)) {
      const dist = poseDistance(view.pose, poseOf(d, t, f0, f1, a));
      assert.notEqual(dist, null, 'fewer than half the points of a figure were drawn');
      if (dist <= kSamePoseM) matches.push({ dance: d.id, track: id });
      else if (dist <= kDistinctPoseM) near.push({ dance: d.id, track: id, dist });
    }
  }
  assert.equal(new Set(matches.map((m) => m.track)).size, 1,
               `the pose drawn under "${view.label}" at frame ${f0}+${a.toFixed(3)} is that of ${JSON.stringify(matches)}: ` +
               'expected exactly one track');
  const sameDance = near.filter((n) => matches.some((m) => m.dance === n.dance));
  assert.deepEqual(sameDance, [], `the pose under "${view.label}" is within ${kDistinctPoseM} m of other tracks: cannot tell them apart`);
  return { track: matches[0].track, dances: matches.map((m) => m.dance) };
}

// The condition whose motion the server put in a track of the trial's data.
function conditionOfData(track) {
  const found = [];
  for (const d of dances) {
    for (const [id, t] of Object.entries(d.tracks)) {
      if (t.originText === track.origin && t.offsetsText === track.offsets_mm) found.push({ dance: d.id, track: id });
    }
  }
  assert.equal(found.length >= 1 && new Set(found.map((f) => f.track)).size, 1, `a trial track is not one of the study's: ${JSON.stringify(found)}`);
  return found[0];
}

// ---- the server and the database ------------------------------------------------------------------

function serve() {
  return serveStudy(args.cli, args.study, args.db, 0);
}

// RFC 4180 (docs/study.md: CRLF, quoted fields).
function parseCsv(text) {
  const rows = [];
  let row = [];
  let field = '';
  let quoted = false;
  for (let i = 0; i < text.length; i++) {
    const c = text[i];
    if (quoted) {
      if (c === '"' && text[i + 1] === '"') { field += '"'; i++; }
      else if (c === '"') quoted = false;
      else field += c;
    } else if (c === '"') quoted = true;
    else if (c === ',') { row.push(field); field = ''; }
    else if (c === '\r' && text[i + 1] === '\n') { row.push(field); rows.push(row); row = []; field = ''; i++; }
    else field += c;
  }
  if (field !== '' || row.length) { row.push(field); rows.push(row); }
  const [head, ...body] = rows;
  return body.map((r) => Object.fromEntries(head.map((h, i) => [h, r[i]])));
}

const scratch = mkdtempSync(path.join(os.tmpdir(), 'keypose-study-controls-'));
// Every stored vote, through the CLI (the database's own reader).
function storedVotes() {
  const csv = path.join(scratch, 'votes.csv');
  execFileSync(args.cli, ['study', 'results', '--db', args.db, '--study', args.study, '--csv', csv], { stdio: 'ignore' });
  return parseCsv(readFileSync(csv, 'utf8'));
}
function storedVotesIfAny() {
  try { return storedVotes(); } catch (e) { return []; }  // no vote yet: results has nothing to say
}

// ---- a seeded generator ---------------------------------------------------------------------------

function mulberry32(seed) {
  let a = seed >>> 0;
  return () => {
    a = (a + 0x6d2b79f5) >>> 0;
    let t = a;
    t = Math.imul(t ^ (t >>> 15), t | 1);
    t ^= t + Math.imul(t ^ (t >>> 7), t | 61);
    return ((t ^ (t >>> 14)) >>> 0) / 4294967296;
  };
}
function shuffle(items, rng) {
  for (let i = items.length - 1; i > 0; i--) {
    const j = Math.floor(rng() * (i + 1));
    [items[i], items[j]] = [items[j], items[i]];
  }
  return items;
}

// ---- the page -------------------------------------------------------------------------------------

let base = null;
let server = null;

function watch(page, log) {
  page.on('console', (m) => {
    if (m.type() !== 'error' && m.type() !== 'warning') return;
    // The vote refused on purpose (a broken player) is a 409 the browser reports.
    if (log.expect409 && /status of 409/.test(m.text())) return;
    log.problems.push(`console.${m.type()}: ${m.text()}`);
  });
  page.on('pageerror', (e) => log.problems.push(`uncaught: ${e.stack || e.message}`));
  page.on('requestfailed', (r) => {
    const aborted = r.failure()?.errorText === 'net::ERR_ABORTED' && new URL(r.url()).pathname.startsWith('/media/');
    if (!aborted) log.problems.push(`request failed: ${r.url()}: ${r.failure()?.errorText}`);
  });
  page.on('request', (r) => {
    if (!r.url().startsWith(base) && !r.url().startsWith('data:')) log.problems.push(`outside request: ${r.url()}`);
    if (new URL(r.url()).pathname === '/api/vote') log.votes.push({ body: r.postDataJSON(), status: null, request: r });
  });
  page.on('response', async (r) => {
    const p = new URL(r.url()).pathname;
    if (p === '/api/trial') {
      try { log.trials.push(await r.json()); } catch (e) { /* a reload cut it */ }
    } else if (p === '/api/vote') {
      const v = log.votes.find((x) => x.request === r.request());
      if (v) { v.status = r.status(); try { v.answer = await r.json(); } catch (e) { v.answer = null; } }
    }
  });
}

// Two animation frames: whatever the last act changed is drawn.
const settle = (page) => page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));

// Waits for trial `index` on the page, drawn; returns the /api/trial answer it was built from (the
// last one after the `mark`-th).
async function waitForTrial(page, index, log, mark) {
  await page.waitForFunction((t) => document.querySelector('#study-progress').textContent === t &&
    !document.querySelector('#study-trial').hidden && window.keyposeStudy.player &&
    window.keyposeStudy.player.shown().every((v) => v.pose !== null), `Trial ${index + 1} of ${study.trials_per_participant}`);
  for (let i = 0; i < 250; i++) {
    const trial = log.trials.slice(mark).reverse().find((t) => !t.done && t.index === index);
    if (trial) return trial;
    await new Promise((r) => setTimeout(r, 20));
  }
  assert.fail(`no /api/trial answer for trial ${index} was seen`);
}

// The controls of the trial section, as selectors (tag, id, data-action, data-choice), in page order.
const controlsOf = (page) => page.$$eval(
  '#study-trial button, #study-trial input, #study-trial select, #study-trial textarea, #study-trial a[href], ' +
  '#study-trial canvas, #study-trial [contenteditable], #study-trial [tabindex]:not([tabindex="-1"]), #study-trial audio[controls], #study-trial video',
  (els) => els.map((e) => e.tagName.toLowerCase() + (e.id ? '#' + e.id : '') +
    (e.dataset.action ? `[data-action=${e.dataset.action}]` : '') + (e.dataset.choice ? `[data-choice=${e.dataset.choice}]` : '')));

// Everything the checks need, read in the page at one moment.
const snapshot = (page) => page.evaluate(() => {
  const p = window.keyposeStudy.player;
  const views = [...document.querySelectorAll('#study-player .kp-view')];
  return {
    shown: p.shown(),
    state: p.state(),
    dom: views.map((v) => {
      const label = v.querySelector('.kp-label');
      const box = v.getBoundingClientRect();
      const lb = label.getBoundingClientRect();
      const visible = !label.hidden && getComputedStyle(label).visibility !== 'hidden' && getComputedStyle(label).display !== 'none' && lb.width > 0;
      return { x: box.left, labelX: lb.left, text: visible ? label.textContent : null, track: v.getAttribute('data-track'),
               labelColour: getComputedStyle(label).color };
    }),
    ticks: document.querySelectorAll('#study-player .kp-ticks').length,
  };
});

// The colours of the figure's opaque pixels in each canvas, most frequent first.
const figureColours = (page) => page.evaluate(() => [...document.querySelectorAll('#study-player canvas.kp-canvas')].map((c) => {
  const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
  const count = new Map();
  for (let i = 0; i < d.length; i += 4) {
    if (d[i + 3] !== 255) continue;
    const k = d[i] + ',' + d[i + 1] + ',' + d[i + 2];
    count.set(k, (count.get(k) || 0) + 1);
  }
  return [...count.entries()].sort((a, b) => b[1] - a[1]).slice(0, 3);
}));

// The checks after every act: the labels A | Original | B left to right, each on the track the
// server sent under it, by the player's mapping, by the screen and by the drawn pose.
async function checkLabels(page, trial, expect, what) {
  await settle(page);
  const s = await snapshot(page);
  const ids = trial.player.tracks.map((t) => t.id);
  assert.deepEqual(s.shown.map((v) => v.label), ['A', 'Original', 'B'], `${what}: the player's labels`);
  assert.deepEqual(s.shown.map((v) => v.track), ids, `${what}: the tracks under A, Original, B`);
  assert.deepEqual(s.state.order, ids, `${what}: the player's order`);
  assert.equal(s.state.locked, true, `${what}: the player is not locked`);
  assert.equal(s.state.blind, false, `${what}: blind mode`);
  // On the screen: the labels A, Original, B from left to right, each on its own view.
  const onScreen = [...s.dom].sort((a, b) => a.labelX - b.labelX);
  assert.deepEqual(onScreen.map((d) => d.text), ['A', 'Original', 'B'], `${what}: the labels on the screen, left to right`);
  assert.deepEqual(s.dom.map((d) => d.track), ids, `${what}: the views' data-track`);
  for (let i = 0; i < 3; i++) assert.ok(s.dom[i].labelX >= s.dom[i].x - 1 && s.dom[i].labelX < s.dom[i].x + 40, `${what}: label ${i} is not on its view`);
  assert.equal(s.dom[0].labelColour, s.dom[2].labelColour, `${what}: A and B labelled in different colours`);
  assert.equal(s.ticks, 0, `${what}: keypose ticks under the scrub bar`);
  // The colours: one for both reconstructions, another for the original.
  assert.equal(s.shown[0].colour, s.shown[2].colour, `${what}: A and B drawn in different colours`);
  assert.notEqual(s.shown[0].colour, s.shown[1].colour, `${what}: the original drawn like the reconstructions`);
  // The poses drawn: the motion of the condition the server put under each label.
  const drawn = s.shown.map((v) => identify(v));
  assert.deepEqual(drawn.map((d) => d.track), [expect.A.track, 'original', expect.B.track],
                   `${what}: the conditions drawn under A, Original, B (the server sent ${expect.A.track} under A)`);
  for (const d of drawn) assert.ok(d.dances.includes(expect.A.dance), `${what}: a figure of another dance`);
  return s;
}

const keys = [' ', 'ArrowLeft', 'ArrowRight', 'j', 'k', 'J', 'K', 'b', 's', 'l', 'a', 'o', 'Escape', 'Home', 'End', 'PageDown', '1', '2'];

// One act per control found (and the keys, the figures' drags, a reload), as {name, run}.
function actsFor(controls, rng) {
  const acts = [];
  let canvas = 0;
  for (const c of controls) {
    if (c === 'canvas') {
      const n = canvas++;
      acts.push({ name: `drag figure ${n}`, run: async (page) => {
        const box = await page.locator('#study-player canvas.kp-canvas').nth(n).boundingBox();
        await page.mouse.move(box.x + box.width / 2, box.y + box.height / 2);
        await page.mouse.down();
        await page.mouse.move(box.x + box.width / 2 + (rng() - 0.5) * 300, box.y + box.height / 2, { steps: 4 });
        await page.mouse.up();
      } });
      acts.push({ name: `double-click figure ${n}`, run: (page) => page.locator('#study-player canvas.kp-canvas').nth(n).dblclick() });
    } else if (c === 'input[data-action=scrub]' || c === 'input[data-action=speed]') {
      acts.push({ name: `click ${c}`, run: async (page) => {
        const l = page.locator(`#study-trial ${c}`);
        const box = await l.boundingBox();
        await l.click({ position: { x: Math.max(1, box.width * rng()), y: box.height / 2 } });
      } });
      acts.push({ name: `arrow on ${c}`, run: (page) => page.locator(`#study-trial ${c}`).press(rng() < 0.5 ? 'ArrowLeft' : 'ArrowRight') });
    } else if (c === 'select#study-confidence') {
      acts.push({ name: 'confidence', run: (page) => page.selectOption('#study-confidence', String(1 + Math.floor(rng() * 5))) });
    } else if (c === 'textarea#study-comment') {
      acts.push({ name: 'comment', run: (page) => page.fill('#study-comment', `jk JK, "space" ${Math.floor(rng() * 100)}\nsecond line`) });
    } else if (c === 'button#study-submit') {
      continue;  // the vote, at the end
    } else {
      // Known or not (a Blind or Swap a future player might offer): clicked like any other.
      acts.push({ name: `click ${c}`, run: (page) => page.locator(`#study-trial ${c}`).first().click() });
    }
  }
  for (const k of keys) acts.push({ name: `key ${JSON.stringify(k)}`, run: (page) => page.keyboard.press(k) });
  acts.push({ name: 'reload', reload: true, run: (page) => page.reload() });
  // A window made narrow or wide (a phone, a large screen): the figures stay in their order.
  acts.push({ name: 'resize the window', run: (page) => page.setViewportSize({ width: 360 + Math.floor(rng() * 1200), height: 500 + Math.floor(rng() * 500) }) });
  // What a participant could type in the browser's console: the player's own setters.
  acts.push({ name: 'console: setOrder, setBlind, setLabels', run: (page) => page.evaluate(() => {
    const pl = window.keyposeStudy.player;
    pl.setOrder(pl.state().order.slice().reverse());
    pl.setBlind(true);
    pl.setLabels(false);
    pl.nextKeypose();
  }) });
  // Every act once, then a few again, in a shuffled order.
  const again = shuffle(acts.slice(), rng).slice(0, Math.ceil(acts.length / 3));
  return shuffle(acts.concat(again), rng);
}

// How the participant votes on a trial (several ways, one per trial in turn).
const votingWays = ['click', 'change of mind', 'double-click submit', 'keyboard'];

async function vote(page, way, choice) {
  const other = choice === 'A' ? 'B' : 'A';
  if (way === 'click') {
    await page.click(`[data-choice="${choice}"]`);
    await page.click('#study-submit');
  } else if (way === 'change of mind') {
    await page.click(`[data-choice="${other}"]`);
    await page.click(`[data-choice="${choice}"]`);
    await page.click('#study-submit');
  } else if (way === 'double-click submit') {
    await page.click(`[data-choice="${choice}"]`);
    await page.dblclick('#study-submit');
  } else {
    await page.focus(`[data-choice="${choice}"]`);
    await page.keyboard.press(' ');
    await page.focus('#study-submit');
    await page.keyboard.press('Enter');
  }
}

async function participant(browser, number, log) {
  const rng = mulberry32((Number(args.seed) * 7919 + number * 104729) >>> 0);
  const context = await browser.newContext();
  const page = await context.newPage();
  watch(page, log);
  await page.goto(base + '/');
  let mark = log.trials.length;
  await page.dblclick('#study-start');  // a double click makes one participant (checked below)
  const total = study.trials_per_participant;
  let token = null;
  let answered = 0;
  for (let index = 0; index < total; index++) {
    let trial = await waitForTrial(page, index, log, mark);
    token = token || new URL(page.url()).searchParams.get('token');
    const what0 = `participant ${number}, trial ${index}`;

    // The data: locked, no keypose times, tracks with only their id, label and motion.
    const p = trial.player;
    assert.equal(p.locked, true, `${what0}: player data not locked`);
    assert.equal(JSON.stringify(Object.keys(p)).match(/keypose|colou?r|note|label/i), null, `${what0}: player data keys ${Object.keys(p)}`);
    assert.deepEqual(p.tracks.map((t) => t.label), ['A', 'Original', 'B'], `${what0}: the tracks' labels`);
    for (const t of p.tracks) assert.deepEqual(Object.keys(t).sort(), ['id', 'label', 'offsets_mm', 'origin'], `${what0}: a track's fields`);
    assert.deepEqual(p.order, p.tracks.map((t) => t.id), `${what0}: order vs the tracks' order`);
    const expect = { A: conditionOfData(p.tracks[0]), original: conditionOfData(p.tracks[1]), B: conditionOfData(p.tracks[2]) };
    assert.equal(expect.original.track, 'original');
    assert.deepEqual([expect.A.track, expect.B.track].sort(), [...conditions].sort(), `${what0}: the two conditions`);

    // Nothing on the page or in its address names a condition or the method: the title, the
    // text, every attribute (titles, ARIA labels, alt texts, data-*), the URL, the song's URL.
    const words = await page.evaluate(() => {
      const out = [document.title, document.body.innerText, location.href];
      for (const e of document.querySelectorAll('*')) for (const a of e.attributes) out.push(a.value);
      return out;
    });
    const cue = words.find((w) => /keypose|uniform|reconstruct|condition|blind|swap/i.test(w));
    assert.equal(cue, undefined, `${what0}: the page says ${JSON.stringify(String(cue).slice(0, 200))}`);
    assert.equal(await page.title(), 'Dance study', `${what0}: the page title`);
    assert.match(page.url(), new RegExp(`^${base}/\\?token=[0-9a-f]{32}$`), `${what0}: the page's address`);
    if (p.audio) assert.match(p.audio.src, /^\/media\/d\d+\.[a-z0-9]+\?token=[0-9a-f]{32}$/, `${what0}: the song's address`);

    // The controls: exactly the allowed ones.
    const controls = await controlsOf(page);
    const allowed = kAllowedControls.concat(p.audio ? ['button[data-action=mute]'] : []);
    await checkLabels(page, trial, expect, `${what0}, shown`);
    const s0 = await snapshot(page);
    const colours = await figureColours(page);
    assert.deepEqual(colours[0][0][0].split(',').map(Number), kLockedColour, `${what0}: A's figure colour ${JSON.stringify(colours[0])}`);
    assert.deepEqual(colours[2][0][0].split(',').map(Number), kLockedColour, `${what0}: B's figure colour ${JSON.stringify(colours[2])}`);
    assert.deepEqual(colours[1][0][0].split(',').map(Number), kOriginalColour, `${what0}: the original's colour ${JSON.stringify(colours[1])}`);
    assert.equal(s0.shown.length, 3);

    // Every control, the keys, the figures and a reload, in this trial's order.
    const acts = actsFor(controls, rng);
    for (const act of acts) {
      mark = log.trials.length;
      await act.run(page);
      if (act.reload) {
        const before = trial;
        trial = await waitForTrial(page, index, log, mark);
        assert.deepEqual(trial.player.tracks.map((t) => t.id), before.player.tracks.map((t) => t.id), `${what0}: the ids changed on a reload`);
      }
      await checkLabels(page, trial, expect, `${what0}, after ${act.name}`);
    }
    // Typing in the comment moves no figure and starts nothing.
    await page.evaluate(() => window.keyposeStudy.player.pause());
    const still = (await snapshot(page)).state;
    await page.fill('#study-comment', '');
    await page.locator('#study-comment').pressSequentially('jkJK  ←→ kkk jjj');
    await settle(page);
    const after = (await snapshot(page)).state;
    assert.equal(after.playing, false, `${what0}: typing in the comment started the player`);
    assert.equal(after.frame, still.frame, `${what0}: typing in the comment moved the player`);
    assert.deepEqual(controls.slice().sort(), allowed.slice().sort(), `${what0}: the trial page's controls`);

    const choice = rng() < 0.5 ? 'A' : 'B';
    if (index === 1) {
      // A broken player: it draws B's track under the label A and A's under B (the labels stay,
      // as in the issue). The page sends what its player draws; the server refuses it, stores
      // nothing, and the page shows the trial again.
      const before = storedVotesIfAny().length;
      log.expect409 = true;
      await page.click(`[data-choice="${choice}"]`);
      await page.evaluate(() => {
        const pl = window.keyposeStudy.player;
        const t = pl.views[0].track;
        pl.views[0].track = pl.views[2].track;
        pl.views[2].track = t;
        pl.dirty = true;
      });
      await settle(page);
      const broken = (await snapshot(page)).shown;
      assert.deepEqual(broken.map((v) => v.track), [trial.player.tracks[2].id, 'original', trial.player.tracks[0].id]);
      const sent = log.votes.length;
      mark = log.trials.length;
      await page.click('#study-submit');
      await page.waitForFunction(() => /do not match/.test(document.querySelector('#study-error').textContent));
      const refused = log.votes[sent];
      assert.ok(refused, 'no vote was sent');
      assert.deepEqual(refused.body.shown, { A: trial.player.tracks[2].id, B: trial.player.tracks[0].id });
      for (let i = 0; i < 50 && refused.status === null; i++) await new Promise((r) => setTimeout(r, 20));
      assert.equal(refused.status, 409, `the broken page's vote: ${refused.status} ${JSON.stringify(refused.answer)}`);
      assert.equal(refused.answer.status, 'mismatch');
      assert.equal(storedVotesIfAny().length, before, 'a refused vote was stored');
      trial = await waitForTrial(page, index, log, mark);
      log.expect409 = false;
      await checkLabels(page, trial, expect, `${what0}, shown again after the refused vote`);
      assert.match(await page.textContent('#study-error'), /answer it again/);
    }

    // The vote, and the database.
    // What is drawn under each label as the participant votes (by label, wherever it is).
    const underLabel = {};
    for (const v of (await snapshot(page)).shown) if (v.label === 'A' || v.label === 'B') underLabel[v.label] = identify(v).track;
    assert.ok(underLabel.A && underLabel.B, `${what0}: no figure labelled A or B`);
    const way = votingWays[(index + number) % votingWays.length];
    const sent = log.votes.length;
    mark = log.trials.length;
    await vote(page, way, choice);
    if (index + 1 < total) await waitForTrial(page, index + 1, log, mark);
    else await page.waitForSelector('#study-done:not([hidden])');
    answered++;
    await new Promise((r) => setTimeout(r, 300));  // a second submission of a double click, if any, has gone
    const mine = log.votes.slice(sent);
    assert.equal(mine.length, 1, `${what0} (${way}): ${mine.length} votes sent`);
    for (const v of mine) {
      assert.deepEqual(v.body.shown, { A: trial.player.tracks[0].id, B: trial.player.tracks[2].id }, `${what0} (${way}): the vote's shown`);
      assert.equal(v.body.choice, choice, `${what0} (${way}): the vote's choice`);
      assert.equal(v.body.trial, index, `${what0} (${way}): the vote's trial`);
    }
    const rows = storedVotes().filter((r) => r.token === token);
    assert.equal(rows.length, answered, `${what0} (${way}): ${rows.length} votes stored after ${answered} answers`);
    const row = rows.find((r) => Number(r.trial) === index);
    assert.ok(row, `${what0}: no vote stored for the trial`);
    assert.equal(row.choice, choice, `${what0}: the stored choice`);
    assert.equal(row.condition_a, underLabel.A, `${what0}: stored condition_a vs the figure drawn under A`);
    assert.equal(row.condition_b, underLabel.B, `${what0}: stored condition_b vs the figure drawn under B`);
    assert.equal(row.chosen_condition, underLabel[choice],
                 `${what0}: the participant chose the figure under ${choice} (${underLabel[choice]}); stored chosen_condition ${row.chosen_condition}`);
    assert.equal(row.dance_id, expect.A.dance, `${what0}: the stored dance`);
    log.checked.push({ participant: number, trial: index, way, choice, condition_a: row.condition_a, chosen: row.chosen_condition, acts: acts.length });
  }
  await page.waitForSelector('#study-done:not([hidden])');
  await context.close();
  // One participant per person, however they clicked: the numbers counterbalance the sides.
  const admin = server.out.match(/^admin {4}(http:\S+)$/m);
  assert.ok(admin, `no admin address in the server's output:\n${server.out}`);
  const progress = await (await fetch(admin[1].replace('/admin?', '/api/admin/progress?'))).json();
  assert.equal(progress.participants, number + 1, `participants after ${number + 1} people: ${JSON.stringify(progress)}`);
  assert.equal(progress.complete, number + 1);
}

test('every control of every trial page, in shuffled orders: each label stays on its track, and the vote stored is the figure chosen', async () => {
  server = await serve();
  base = server.url;
  const browser = await launch();
  const log = { problems: [], trials: [], votes: [], checked: [], expect409: false };
  try {
    for (let n = 0; n < Number(args.participants); n++) await participant(browser, n, log);
    assert.deepEqual(log.problems, []);
  } finally {
    await browser.close();
    server.child.kill('SIGTERM');
    await server.exited;
    rmSync(scratch, { recursive: true, force: true });
  }
  // Both side orders were seen, and both labels chosen.
  assert.deepEqual(new Set(log.checked.map((c) => c.condition_a)).size, 2, 'every trial had the same condition under A');
  assert.deepEqual(new Set(log.checked.map((c) => c.choice)).size, 2, 'every vote chose the same label');
  const acts = log.checked.reduce((n, c) => n + c.acts, 0);
  console.log(`  ${log.checked.length} trials, ${acts} acts, each followed by the checks; votes: ` +
              log.checked.map((c) => `${c.choice}→${c.chosen}`).join(' '));
});
