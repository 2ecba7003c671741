#!/usr/bin/env node
// report.html in real headless Chromium (docs/report.md is the contract checked here).
//
// Usage: node --test-reporter=spec tests/browser/report.test.mjs REPORT_HTML
//                [--name NAME] [--artifacts DIR] [--result RESULT_JSON] [--expect-audio]
//   --result        the result.json written beside the report: the data block must hold it verbatim
//   --expect-audio  the analysis had a song: the player must have it (else the clock checks would
//                   pass vacuously)
//        node tests/browser/report.test.mjs --why-not   (prints why the tests cannot run, or nothing)
//
// One page, loaded once; the checks run in order on it (node:test, no other framework):
//   - it loads from disk: `keyposeReport.ready` resolves; no console error or warning, no uncaught
//     exception, no failed request and no request off the file, during the whole run; the data
//     block holds result.json verbatim, the player's data is within its budget (≤ 1.2 million
//     point-frames per track) at rate = source rate / step;
//   - every plot is drawn: #timeline's <svg> has data-drawn > 0; #gallery has one .figure per
//     keypose of result.json; the three latent canvases have data-drawn > 0 and pixels that are
//     not background; #summary and #tables show the analysis's numbers;
//   - the timeline: hovering a keypose marker shows its time and frame; the wheel zooms (the
//     visible range shrinks), double-click resets it;
//   - the player: playing advances frames at the display rate, the song's clock advances and
//     drives the motion (|time_s − (song time − offset_s)| ≤ 1.5 display frames in every drawn
//     frame, by state().audio_time_s and by the <audio> element's own clock; also after a seek
//     while playing, and at speed 1.5); pause stops both; step moves exactly one display frame; next/previous keypose land
//     on keypose times;
//   - blind mode: no label naming a reconstruction is visible in the player (the original may
//     keep its name), the original is in the middle,
//     the sides are randomised by the seed (the same seed gives the same order; the seeds give
//     both orders); leaving blind mode shows the labels again;
//   - screenshots of every section (and the player in blind mode) into the artefact folder:
//     --artifacts, else $ARTIFACT_DIR, else build/test-artifacts/report/NAME/ in the project.
import { strict as assert } from 'node:assert';
import { existsSync, mkdirSync, readFileSync } from 'node:fs';
import path from 'node:path';
import { pathToFileURL } from 'node:url';

import { launch, projectRoot, readyHookScript, watchPage, whyNoBrowser } from './lib/browser.mjs';

const argv = process.argv.slice(2);
if (argv.includes('--why-not')) {
  process.stdout.write(whyNoBrowser() ?? '');
  process.exit(0);
}
function option(name, fallback) {
  const i = argv.indexOf(name);
  if (i < 0) return fallback;
  const v = argv[i + 1];
  argv.splice(i, 2);
  return v;
}
const name = option('--name', 'report');
const resultPath = option('--result', null);
const expectAudio = argv.includes('--expect-audio');
if (expectAudio) argv.splice(argv.indexOf('--expect-audio'), 1);
const artifacts = path.resolve(
    option('--artifacts', process.env.ARTIFACT_DIR || path.join(projectRoot, 'build', 'test-artifacts', 'report', name)));
const reportPath = argv[0];
if (!reportPath || argv.length !== 1) {
  console.error('usage: report.test.mjs REPORT_HTML [--name NAME] [--artifacts DIR] [--result RESULT_JSON] [--expect-audio]');
  process.exit(1);
}
if (!existsSync(reportPath)) {
  console.error(`report.test.mjs: no such file: ${reportPath}`);
  process.exit(1);
}
const why = whyNoBrowser();
if (why) {
  console.log(`SKIPPED: ${why}`);
  process.exit(0);
}
mkdirSync(artifacts, { recursive: true });

const { test, before, after } = await import('node:test');

// Tolerances, with their reasons.
// The song drives the motion: a drawn frame may lag the song's clock by the frame being drawn
// plus interpolation rounding; the issue allows 1.5 display frames.
const kSyncFrames = 1.5;
// Motion time and song time per wall second while playing at speed 1. Headless Chromium on two
// shared cores stalls now and then for tens of milliseconds; over 1.5 s that is a few per cent.
const kRateLow = 0.8;
const kRateHigh = 1.25;
// How long to play (s) before checking: the issue's ~1.5 s.
const kPlaySeconds = 1.5;
// Frames to ignore at the start of playing: the song's clock starts with the output latency.
const kSettleMs = 250;
// A canvas counts as drawn when at least this many pixels differ from its background (the
// corner pixel) by more than kPixelDelta in a channel: a few hundred pixels are a few short
// lines; an empty or cleared canvas has none. Of those, at least kMinColourPixels must be
// coloured (max − min channel > kChroma): data is drawn in colour (time colour map, track
// colours), axes and grid in grey, so a plot with axes and no data fails.
const kMinInkPixels = 200;
const kPixelDelta = 16;
const kMinColourPixels = 100;
const kChroma = 40;
// Time to wait for `ready` (ms): a long shared dance decodes megabytes of base64 first.
const kReadyTimeoutMs = 60_000;
// Blind-mode seeds tried for the order: with two sides, eight seeds all giving the same order
// would be a 1-in-128 coincidence for a fair seeded shuffle.
const kSeeds = [1, 2, 3, 4, 5, 6, 7, 8];

let browser;
let page;
let problems;
let facts;  // the parts of keyposeReport.data the checks need (not the megabytes of tracks)

const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
const shot = (file) => path.join(artifacts, file);

before(async () => {
  browser = await launch();
  page = await browser.newPage({ viewport: { width: 1280, height: 900 } });
  problems = watchPage(page);
  await page.addInitScript(readyHookScript);
  await page.goto(pathToFileURL(path.resolve(reportPath)).href, { waitUntil: 'load' });
  await page.waitForFunction(
      () => window.__keyposeTest.readyAt !== null || window.__keyposeTest.readyError !== null,
      null, { timeout: kReadyTimeoutMs });
  facts = await page.evaluate(() => {
    const d = window.keyposeReport.data;
    const p = d.player;
    return {
      title: d.title,
      schema: d.schema,
      result: {
        tempo_bpm: d.result.tempo_bpm,
        keyposes: d.result.keyposes.map((k) => ({ frame: k.frame, time_s: k.time_s })),
        beats: d.result.beats_s.length,
        candidates: d.result.candidates.length,
        pca: d.result.pca,
        source: d.result.input?.motion?.source ?? '',
        frames: d.result.frames,
        vocabulary: d.result.vocabulary ? { classes: d.result.vocabulary.classes.length, sequence: d.result.vocabulary.sequence } : null,
      },
      timeline: { keyposes: d.timeline.keyposes, frames: d.timeline.frames, rate_hz: d.timeline.rate_hz },
      gallery: { frames: d.gallery.frames },
      latent: { dim: d.latent.dim, frames: d.latent.frames },
      player: {
        rate_hz: p.rate_hz, frames: p.frames, step: p.step, source_rate_hz: p.source_rate_hz,
        order: p.order, keyposes_s: p.keyposes_s,
        tracks: p.tracks.map((t) => ({ id: t.id, label: t.label })),
        points: p.points,
        audio: p.audio ? { offset_s: p.audio.offset_s, embedded: p.audio.src.startsWith('data:') } : null,
      },
      audioElements: document.querySelectorAll('#player audio').length,
      resultJson: JSON.stringify(d.result),
    };
  });
  // Every drawn frame of the report's player, while a check records.
  await page.evaluate(() => {
    const t = window.__keyposeTest;
    t.recording = false;
    t.frames = [];
    // The song's own clock, read from the <audio> element beside the drawing, independently of
    // what state() reports as audio_time_s.
    const audio = document.querySelector('#player audio');
    window.keyposeReport.player.on('frame', (s) => {
      if (t.recording) t.frames.push({ wall_ms: performance.now(), live_audio_s: audio ? audio.currentTime : null, ...s });
    });
  });
});

after(async () => {
  await browser?.close();
});

test('the page loads: ready resolves, schema keypose-report/1, no console error', async () => {
  const t = await page.evaluate(() => window.__keyposeTest);
  assert.equal(t.readyError, null, `keyposeReport.ready rejected: ${t.readyError}`);
  assert.notEqual(t.readyAt, null);
  assert.equal(facts.schema, 'keypose-report/1');
  const errors = await page.evaluate(() => (window.keyposeReport.errors || []).map((e) => String(e && (e.stack || e.message) || e)));
  assert.deepEqual(errors, [], 'keyposeReport.errors: sections that could not be drawn');
  console.log(`  ready ${t.readyAt.toFixed(0)} ms after navigation start`);
  if (resultPath) {
    assert.deepEqual(JSON.parse(facts.resultJson), JSON.parse(readFileSync(resultPath, 'utf8')),
                     'the data block\'s "result" is not result.json verbatim');
  }
  const p = facts.player;
  assert.ok(p.frames * p.points <= 1.2e6, `player: ${p.frames} frames × ${p.points} points > 1.2 million`);
  assert.ok(Math.abs(p.rate_hz * p.step - p.source_rate_hz) < 1e-6 * p.source_rate_hz,
            `player: rate_hz ${p.rate_hz} × step ${p.step} ≠ source_rate_hz ${p.source_rate_hz}`);
  if (expectAudio) assert.notEqual(p.audio, null, 'the analysis had a song, the player has none');
  assert.equal(facts.audioElements, p.audio ? 1 : 0, '<audio> elements in #player');
  assert.deepEqual(problems, [], 'the page reported problems while loading');
});

test('#summary shows the title, the tempo and the counts', async () => {
  const text = await page.locator('#summary').innerText();
  assert.ok(text.includes(facts.title), `#summary does not name "${facts.title}": ${text}`);
  const tempo = facts.result.tempo_bpm;
  assert.ok([0, 1, 2].some((k) => text.includes(tempo.toFixed(k))),
            `#summary does not show the tempo ${tempo} BPM: ${text}`);
  assert.ok(new RegExp(`\\b${facts.result.keyposes.length}\\b`).test(text),
            `#summary does not show the keypose count ${facts.result.keyposes.length}: ${text}`);
  await page.locator('#summary').screenshot({ path: shot('summary.png') });
});

test('#timeline: the <svg> is drawn', async () => {
  const drawn = await page.evaluate(() => {
    const svg = document.querySelector('#timeline svg');
    if (!svg) return null;
    return { drawn: Number(svg.getAttribute('data-drawn')),
             shapes: svg.querySelectorAll('path, line, polyline, circle, rect').length };
  });
  assert.notEqual(drawn, null, 'no <svg> in #timeline');
  assert.ok(drawn.drawn > 0, `#timeline svg data-drawn = ${drawn.drawn}`);
  assert.ok(drawn.shapes > 0, '#timeline svg holds no shape');
  await page.locator('#timeline').screenshot({ path: shot('timeline.png') });
});

// The timeline's keypose markers and tooltip are found by what report.js draws: one `g.keypose`
// per keypose in view (data-index, data-frame, data-time-s; its drawing is centred on the
// keypose's x, from the top strip down), and `#timeline-tooltip`; the visible range is what
// `.timeline-readout` says. docs/report.md names none of these (it says only "hovering a keypose
// shows its time and frame"). The pointer goes to the marker's x, just below its top.
const markerBoxes = () => page.evaluate(() => [...document.querySelectorAll('#timeline svg g.keypose')].map((g) => {
  const r = g.getBoundingClientRect();
  return { index: Number(g.dataset.index), frame: Number(g.dataset.frame), time_s: Number(g.dataset.timeS),
           x: r.left + r.width / 2, y: r.top + 8 };
}));
const nextFrame = () => page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));

test('#timeline: hovering a keypose marker shows its time and frame', async () => {
  await page.locator('#timeline').scrollIntoViewIfNeeded();
  const marks = await markerBoxes();
  const ks = facts.result.keyposes;
  assert.equal(marks.length, ks.length, 'keypose markers on the timeline vs result.keyposes');
  assert.deepEqual(marks.map((m) => m.frame), ks.map((k) => k.frame), 'markers\' frames vs result.keyposes');
  const tooltip = page.locator('#timeline-tooltip');
  for (const i of [...new Set([0, Math.floor(ks.length / 2), ks.length - 1])]) {
    const m = marks[i];
    await page.mouse.move(m.x, m.y);
    await nextFrame();
    assert.ok(await tooltip.isVisible(), `no tooltip over keypose ${i + 1}`);
    const text = await tooltip.innerText();
    const k = ks[i];
    assert.ok(text.includes(k.time_s.toFixed(3)) || text.includes(k.time_s.toFixed(2)),
              `tooltip over keypose ${i + 1} (${k.time_s} s) says: ${text}`);
    assert.ok(new RegExp(`frame\\s*${k.frame}\\b`).test(text), `tooltip over keypose ${i + 1} (frame ${k.frame}) says: ${text}`);
    if (i === Math.floor(ks.length / 2)) await page.locator('#timeline').screenshot({ path: shot('timeline-tooltip.png') });
  }
  // Away from every marker (the middle between two, in the lower panel) the tooltip goes.
  await page.mouse.move(0, 0);
  await nextFrame();
  assert.ok(!(await tooltip.isVisible()), 'the tooltip stays after the pointer left');
});

test('#timeline: the wheel zooms, double-click resets', async () => {
  const readout = page.locator('#timeline .timeline-readout');
  const before = await readout.innerText();
  const marks = await markerBoxes();
  assert.ok(marks.length >= 2, 'fewer than two keypose markers');
  const box = await page.locator('#timeline svg').boundingBox();
  const a = marks[0];
  const b = marks[marks.length - 1];
  await page.mouse.move((a.x + b.x) / 2, box.y + box.height / 2);
  await page.mouse.wheel(0, -600);  // wheel up: zoom in about the pointer
  await nextFrame();
  const zoomed = await readout.innerText();
  assert.notEqual(zoomed, before, `the visible range did not change: "${before}"`);
  const m = /Showing ([\d.]+)–([\d.]+) s of ([\d.]+) s/.exec(zoomed);
  assert.ok(m, `readout after zoom: "${zoomed}"`);
  assert.ok(Number(m[2]) - Number(m[1]) < Number(m[3]), `the visible range did not shrink: "${zoomed}"`);
  // The drawing changed with it: two markers still in view moved apart.
  const after = await markerBoxes();
  const inView = after.filter((x) => x.x >= box.x && x.x <= box.x + box.width);
  if (inView.length >= 2) {
    const i = inView[0];
    const j = inView[inView.length - 1];
    const was = marks[j.index].x - marks[i.index].x;
    assert.ok(j.x - i.x > was + 1,
              `keyposes ${i.index + 1} and ${j.index + 1} were ${was} px apart and are ${j.x - i.x} px after zooming in`);
  } else {
    console.log(`  note: ${inView.length} keypose marker(s) in view after zooming in`);
  }
  await page.locator('#timeline').screenshot({ path: shot('timeline-zoomed.png') });
  await page.mouse.dblclick((a.x + b.x) / 2, box.y + box.height / 2);
  await nextFrame();
  assert.equal(await readout.innerText(), before, 'double-click did not reset the visible range');
});

test('#gallery: one drawn figure per keypose', async () => {
  const k = facts.result.keyposes.length;
  assert.ok(k > 0, 'the analysis found no keypose: nothing to check in the gallery');
  assert.equal(facts.timeline.keyposes.length, k, 'timeline.keyposes vs result.keyposes');
  assert.equal(facts.gallery.frames.length, k, 'gallery.frames vs result.keyposes');
  const figures = await page.evaluate(() => [...document.querySelectorAll('#gallery .figure')].map((f) => {
    const el = f.hasAttribute('data-drawn') ? f : f.querySelector('[data-drawn]');
    return el ? Number(el.getAttribute('data-drawn')) : null;
  }));
  assert.equal(figures.length, k, `#gallery .figure count vs ${k} keyposes`);
  const empty = figures.map((d, i) => [d, i]).filter(([d]) => !(d > 0)).map(([, i]) => i);
  assert.deepEqual(empty, [], 'gallery figures with data-drawn missing or 0 (indices)');
  await page.locator('#gallery').screenshot({ path: shot('gallery.png') });
});

test('#vocabulary: one drawn card per pose class and the beats coloured by class', async () => {
  const v = facts.result.vocabulary;
  assert.ok(v, 'result.vocabulary missing');
  const k = facts.result.keyposes.length;
  assert.equal(v.sequence.length, k, 'vocabulary.sequence vs result.keyposes');
  const cards = await page.evaluate(() => [...document.querySelectorAll('#vocabulary .vocab-card svg')].map((f) => Number(f.getAttribute('data-drawn'))));
  assert.equal(cards.length, v.classes, '#vocabulary cards vs vocabulary.classes');
  assert.deepEqual(cards.filter((d) => !(d > 0)), [], 'class cards without their exemplar drawn');
  const strip = await page.evaluate(() => {
    const s = document.querySelector('#vocabulary .vocab-timeline');
    return s ? { drawn: Number(s.getAttribute('data-drawn')), rects: s.querySelectorAll('rect').length } : null;
  });
  assert.ok(strip, 'no class timeline');
  // Every keypose on its own beat: one coloured beat per keypose (plus the background).
  assert.equal(strip.drawn, k, 'coloured beats vs keyposes');
  assert.equal(strip.rects, k + 1);
  const pattern = await page.locator('#vocabulary .vocab-pattern').textContent();
  assert.ok(pattern.startsWith('Pattern: '), pattern);
  await page.locator('#vocabulary').screenshot({ path: shot('vocabulary.png') });
});

test('#latent: three canvases drawn, with ink', async (t) => {
  if (facts.latent.dim < 3) {
    t.skip(`latent.dim = ${facts.latent.dim} (< 3): no latent plots to draw`);
    return;
  }
  for (const id of ['latent-keyposes', 'latent-keypose-basis', 'latent-uniform-basis']) {
    const c = await page.evaluate(({ id, delta, chroma }) => {
      const el = document.getElementById(id);
      if (!el) return { missing: true };
      if (el.tagName !== 'CANVAS') return { tag: el.tagName };
      const out = { tag: el.tagName, drawn: Number(el.getAttribute('data-drawn')),
                    width: el.width, height: el.height, ink: 0, colour: 0,
                    inside: !!el.closest('#latent') };
      if (!el.width || !el.height) return out;
      const ctx = el.getContext('2d');
      const px = ctx.getImageData(0, 0, el.width, el.height).data;
      const bg = [px[0], px[1], px[2], px[3]];
      for (let i = 0; i < px.length; i += 4) {
        if (Math.abs(px[i] - bg[0]) > delta || Math.abs(px[i + 1] - bg[1]) > delta ||
            Math.abs(px[i + 2] - bg[2]) > delta || Math.abs(px[i + 3] - bg[3]) > delta) {
          out.ink++;
          if (px[i + 3] > 0 && Math.max(px[i], px[i + 1], px[i + 2]) - Math.min(px[i], px[i + 1], px[i + 2]) > chroma) out.colour++;
        }
      }
      return out;
    }, { id, delta: kPixelDelta, chroma: kChroma });
    assert.ok(!c.missing, `no #${id}`);
    assert.equal(c.tag, 'CANVAS', `#${id} is not a <canvas>`);
    assert.ok(c.inside, `#${id} is not inside #latent`);
    assert.ok(c.drawn > 0, `#${id} data-drawn = ${c.drawn}`);
    assert.ok(c.ink >= kMinInkPixels, `#${id}: ${c.ink} non-background pixels of ${c.width}×${c.height}`);
    assert.ok(c.colour >= kMinColourPixels, `#${id}: ${c.colour} coloured pixels of ${c.width}×${c.height} (axes only?)`);
    console.log(`  #${id}: data-drawn ${c.drawn}, ${c.ink} pixels drawn, ${c.colour} in colour`);
  }
  await page.locator('#latent').screenshot({ path: shot('latent.png') });
});

test('#tables: contribution ratios of each basis, the input file', async () => {
  const text = await page.locator('#tables').innerText();
  const tables = await page.locator('#tables table').count();
  assert.ok(tables > 0, 'no <table> in #tables');
  // Every basis the analysis computed shows its ρ(1) as a fraction or a percentage.
  for (const basis of ['keypose', 'uniform', 'all_frames']) {
    const pca = facts.result.pca?.[basis];
    if (!pca) continue;
    const rho = pca.contribution[0];
    const forms = [2, 3, 4].map((k) => rho.toFixed(k)).concat([0, 1, 2].map((k) => (100 * rho).toFixed(k)));
    assert.ok(forms.some((f) => text.includes(f)),
              `#tables does not show ρ(1) = ${rho} of the ${basis} basis (as any of ${forms.join(', ')})`);
  }
  const base = path.basename(facts.result.source);
  assert.ok(text.includes(base), `#tables does not name the input ${base}`);
  await page.locator('#tables').screenshot({ path: shot('tables.png') });
});

test('whole page screenshot', async () => {
  await page.screenshot({ path: shot('page.png'), fullPage: true });
});

// The player -----------------------------------------------------------------------------------

const state = () => page.evaluate(() => window.keyposeReport.player.state());
// Calls a method of the report's player, then waits two animation frames: the player draws (and
// updates its labels) in its next animation frame.
const call = (method, ...args) => page.evaluate(({ method, args }) => {
  const r = window.keyposeReport.player[method](...args);
  return new Promise((done) => requestAnimationFrame(() => requestAnimationFrame(() => done(r))));
}, { method, args });

// Records the report's player's drawn frames for `ms` while it plays, and measures them after the
// first kSettleMs: motion and song seconds per wall second, and the worst distance between the
// drawn motion time and the song's clock, two ways: the API's (state().audio_time_s, "the song
// time the frame was drawn at" in player.js) and the <audio> element's own currentTime, read in
// the same task as the drawing (independent of the player's bookkeeping).
const liveState = () => page.evaluate(() => {
  const a = document.querySelector('#player audio');
  return { ...window.keyposeReport.player.state(), live_audio_s: a ? a.currentTime : null };
});

async function recordPlaying(ms) {
  await page.evaluate(() => { window.__keyposeTest.frames = []; window.__keyposeTest.recording = true; });
  const polled = [];
  const wall0 = Date.now();
  while (Date.now() - wall0 < ms) {
    await sleep(250);
    polled.push(await liveState());
  }
  await page.evaluate(() => { window.__keyposeTest.recording = false; });
  const frames = await page.evaluate(() => window.__keyposeTest.frames);
  const p = facts.player;
  const settled = frames.filter((f) => f.wall_ms - frames[0].wall_ms >= kSettleMs);
  const out = { frames, settled, polled, last: await state() };
  if (settled.length < 2) return out;
  const first = settled[0];
  const last = settled[settled.length - 1];
  const wall_s = (last.wall_ms - first.wall_ms) / 1000;
  out.motionRate = (last.time_s - first.time_s) / wall_s;
  out.drawsPerS = (settled.length - 1) / wall_s;
  if (p.audio) {
    out.audioNull = settled.filter((f) => f.audio_time_s === null || f.live_audio_s === null).length;
    out.audioRate = (last.live_audio_s - first.live_audio_s) / wall_s;
    const apart = (key) => (f) => Math.abs(f.time_s - (f[key] - p.audio.offset_s));
    out.worstApi = Math.max(...settled.map(apart('audio_time_s')));
    out.worstLive = Math.max(...settled.map(apart('live_audio_s')));
    out.polledApi = Math.max(...polled.map(apart('audio_time_s')));
    // Between frames, time_s is the last drawn frame's and the song has gone on since: the two
    // differ by up to the time since that frame (informational only).
    out.polledLive = Math.max(...polled.map(apart('live_audio_s')));
  }
  return out;
}

function checkPlaying(r, speed, what) {
  const p = facts.player;
  assert.ok(r.settled.length >= 10, `${what}: only ${r.frames.length} "frame" events while playing`);
  assert.equal(r.last.playing, true, `${what}: state().playing is false while playing`);
  const motion = r.motionRate / speed;
  const ms = (x) => `${(1000 * x).toFixed(1)} ms`;
  console.log(`  ${what}: ${r.frames.length} frames drawn (${r.drawsPerS.toFixed(1)}/s); motion ` +
              `${r.motionRate.toFixed(3)} s per s at speed ${speed}` +
              (p.audio ? `; song clock ${r.audioRate.toFixed(3)} s per s; worst |time_s − (song − offset_s)| ` +
                         `in a drawn frame: ${ms(r.worstLive)} by the <audio> clock, ${ms(r.worstApi)} by ` +
                         `audio_time_s (bound ${ms(kSyncFrames / p.rate_hz)}); polled between frames: ` +
                         `${ms(r.polledLive)} by the <audio> clock, ${ms(r.polledApi)} by audio_time_s` : ''));
  assert.ok(motion > kRateLow && motion < kRateHigh, `${what}: motion time per wall second ${r.motionRate}`);
  if (!p.audio) return;
  assert.equal(r.audioNull, 0, `${what}: no song time (audio_time_s or the <audio> clock) while the song plays`);
  const audio = r.audioRate / speed;
  assert.ok(audio > kRateLow && audio < kRateHigh,
            `${what}: the song's clock advanced ${r.audioRate} s per wall second (no audio output?)`);
  const bound = kSyncFrames / p.rate_hz;
  assert.ok(r.worstLive <= bound,
            `${what}: a drawn frame was ${r.worstLive} s away from the <audio> clock (bound ${bound} s)`);
  assert.ok(r.worstApi <= bound,
            `${what}: a drawn frame was ${r.worstApi} s away from state().audio_time_s (bound ${bound} s)`);
  assert.ok(r.polled.length >= 4 && r.polledApi <= bound,
            `${what}: state() polled ${r.polled.length} times: time_s and audio_time_s up to ${r.polledApi} s apart`);
}

test('player: playing advances frames, in sync with the song', async () => {
  const p = facts.player;
  const duration = p.frames / p.rate_hz;
  if (!p.audio) console.log('  note: this report has no song: the audio clock is not checked');
  await call('pause');
  await call('seek', duration / 4);
  const s0 = await state();
  await call('play');
  const r = await recordPlaying(kPlaySeconds * 1000);
  assert.ok(r.last.frame > s0.frame, `frame did not advance: ${s0.frame} → ${r.last.frame}`);
  checkPlaying(r, 1, 'from a quarter');
  // A seek while playing takes the song along.
  const target = duration / 2;
  await call('seek', target);
  const r2 = await recordPlaying(kPlaySeconds * 1000);
  assert.ok(r2.settled[0].time_s >= target && r2.settled[0].time_s < target + 1,
            `after seeking to ${target} s while playing, the first settled frame is at ${r2.settled[0].time_s} s`);
  checkPlaying(r2, 1, 'after a seek');
  // Faster: the song follows (docs/report.md: setSpeed, pitch kept).
  await call('setSpeed', 1.5);
  const r3 = await recordPlaying(kPlaySeconds * 1000);
  checkPlaying(r3, 1.5, 'at speed 1.5');
  await call('setSpeed', 1);
  assert.equal((await state()).speed, 1);
});

test('player: pause stops the motion and the song', async () => {
  await call('pause');
  const a = await state();
  await sleep(500);
  const b = await state();
  assert.equal(b.playing, false);
  assert.equal(b.time_s, a.time_s, 'time_s moved while paused');
  assert.equal(b.frame, a.frame, 'frame moved while paused');
  if (facts.player.audio) {
    assert.equal(b.audio_time_s, a.audio_time_s, 'the song went on while paused');
    assert.equal(await page.evaluate(() => document.querySelector('#player audio').paused), true,
                 'the <audio> element still plays while paused');
  }
});

test('player: step moves exactly one display frame', async () => {
  const p = facts.player;
  await call('seek', 10.4 / p.rate_hz);  // between frames 10 and 11
  await call('step', 1);
  const a = await state();
  await call('step', 1);
  const b = await state();
  assert.equal(b.playing, false, 'step must pause');
  assert.equal(b.frame, a.frame + 1, `step(+1): frame ${a.frame} → ${b.frame}`);
  assert.ok(Math.abs(b.time_s - b.frame / p.rate_hz) < 1e-6, `after step, time_s ${b.time_s} is not frame ${b.frame}'s`);
  await call('step', -1);
  const c = await state();
  assert.equal(c.frame, a.frame, `step(−1): frame ${b.frame} → ${c.frame}`);
});

test('player: next and previous keypose land on keypose times', async () => {
  const ks = facts.player.keyposes_s;
  const p = facts.player;
  assert.ok(ks.length >= 2, `${ks.length} keyposes in the player`);
  assert.deepEqual(ks.map((x) => x.toFixed(6)), facts.result.keyposes.map((k) => k.time_s.toFixed(6)),
                   'player.keyposes_s vs result.keyposes time_s');
  const tol = 0.5 / p.rate_hz;
  await call('seek', 0);
  await call('nextKeypose');
  const a = await state();
  const expectA = ks.find((k) => k > tol);
  assert.ok(Math.abs(a.time_s - expectA) <= tol, `first nextKeypose: ${a.time_s}, keypose at ${expectA}`);
  await call('nextKeypose');
  const b = await state();
  const expectB = ks.find((k) => k > expectA + tol);
  assert.ok(Math.abs(b.time_s - expectB) <= tol, `second nextKeypose: ${b.time_s}, keypose at ${expectB}`);
  await call('previousKeypose');
  const c = await state();
  assert.ok(Math.abs(c.time_s - expectA) <= tol, `previousKeypose: ${c.time_s}, keypose at ${expectA}`);
  // One drawn view per track, each with its figure.
  const views = await page.evaluate(() => [...document.querySelectorAll('#player canvas')].map((c) => Number(c.getAttribute('data-drawn'))));
  assert.equal(views.length, facts.player.tracks.length, `${views.length} canvases in #player for ${facts.player.tracks.length} tracks`);
  assert.ok(views.every((d) => d > 0), `player views data-drawn: ${views}`);
  await page.locator('#player').screenshot({ path: shot('player.png') });
});

// Blind mode -----------------------------------------------------------------------------------

// The player's visible text (innerText skips what CSS hides and what `hidden` hides).
const playerText = () => page.locator('#player').innerText();
// What would tell a viewer which side is which reconstruction. The original may stay named.
// The page's own words ("K/J next/previous keypose", "the original between its reconstructions")
// name no side; a label like "Keypose-based …" or "Uniform …" would.
const reconstructionWords = /keypose[- ]based|uniform/i;

test('blind mode: no reconstruction label visible, original in the middle', async () => {
  const reconstructions = facts.player.tracks.filter((t) => t.id !== 'original');
  const before = await playerText();
  for (const t of facts.player.tracks) {
    assert.ok(before.includes(t.label), `without blind mode, the label "${t.label}" is not visible`);
  }
  await call('setBlind', true);
  const s = await state();
  assert.equal(s.blind, true);
  assert.deepEqual([...s.order].sort(), [...facts.player.order].sort(), 'blind order is not a permutation');
  assert.equal(s.order[Math.floor(s.order.length / 2)], 'original', `blind order ${s.order}`);
  const text = await playerText();
  const shown = reconstructions.filter((t) => text.includes(t.label)).map((t) => t.label);
  assert.deepEqual(shown, [], 'reconstruction labels visible in blind mode');
  const lines = text.split('\n').filter((l) => reconstructionWords.test(l));
  assert.deepEqual(lines, [], 'visible lines of the player naming a reconstruction in blind mode');
  await page.locator('#player').screenshot({ path: shot('player-blind.png') });
  await call('setBlind', false);
  const back = await playerText();
  for (const t of facts.player.tracks) {
    assert.ok(back.includes(t.label), `after blind mode, the label "${t.label}" is not visible again`);
  }
});

test('blind mode: the sides are randomised by the seed', async () => {
  const orders = await page.evaluate(async (seeds) => {
    const data = window.keyposeReport.data.player;
    const out = [];
    for (const seed of [...seeds, ...seeds]) {
      const host = document.createElement('div');
      host.style.cssText = 'position:absolute;left:-5000px;top:0;width:900px;height:400px';
      document.body.appendChild(host);
      const p = window.KeyposePlayer.create(host, data, { blind: true, seed });
      p.pause();
      out.push({ seed, order: p.state().order, blind: p.state().blind });
      if (typeof p.destroy === 'function') p.destroy();
      host.remove();
    }
    return out;
  }, kSeeds);
  const key = (o) => o.order.join(',');
  for (const o of orders) {
    assert.equal(o.blind, true, `seed ${o.seed}: created blind, state().blind false`);
    assert.equal(o.order[1], 'original', `seed ${o.seed}: order ${o.order}`);
  }
  const half = kSeeds.length;
  for (let i = 0; i < half; ++i) {
    assert.equal(key(orders[i]), key(orders[i + half]), `seed ${kSeeds[i]} gave two orders`);
  }
  const distinct = new Set(orders.map(key));
  console.log(`  orders over seeds ${kSeeds.join(',')}: ${orders.slice(0, half).map(key).join(' | ')}`);
  assert.ok(distinct.size >= 2, `every seed gave the same order ${[...distinct]}`);
});

test('no console error or warning, no failed or outside request, during the whole run', async () => {
  assert.deepEqual(problems, []);
});
