// The participant's page of `keypose study serve` in headless Chromium (docs/study.md, "Serving
// the study"): consent, every trial with the player (three figures drawn, labels A / Original / B,
// the song playing), a choice, a reload that resumes, the end page; no console error, no request
// outside the server. Usage: node study.test.mjs BASE_URL   (a server on a fresh database)
//                            node study.test.mjs --why-not  (prints why it cannot run, or nothing)
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { launch, whyNoBrowser } from './lib/browser.mjs';

if (process.argv[2] === '--why-not') {
  const why = whyNoBrowser();
  if (why) process.stdout.write(why + '\n');
  process.exit(0);
}
const base = process.argv[2];
if (!base) throw new Error('usage: study.test.mjs BASE_URL');

function watch(page, problems) {
  page.on('console', (m) => { if (m.type() === 'error' || m.type() === 'warning') problems.push(`console.${m.type()}: ${m.text()}`); });
  page.on('pageerror', (e) => problems.push(`uncaught: ${e.stack || e.message}`));
  page.on('requestfailed', (r) => {
    // A song still loading when the participant moves on (the player is destroyed) or reloads is
    // aborted by the browser: expected, not a failure of the server.
    const aborted = r.failure()?.errorText === 'net::ERR_ABORTED' && new URL(r.url()).pathname.startsWith('/media/');
    if (!aborted) problems.push(`request failed: ${r.url()}: ${r.failure()?.errorText}`);
  });
  page.on('request', (r) => { if (!r.url().startsWith(base) && !r.url().startsWith('data:')) problems.push(`outside request: ${r.url()}`); });
}

async function answerCurrent(page, choice) {
  await page.waitForSelector('#study-trial:not([hidden]) canvas.kp-canvas');
  const labels = await page.$$eval('#study-player .kp-label', (els) => els.map((e) => e.textContent.trim()));
  assert.deepEqual(labels, ['A', 'Original', 'B']);
  const html = await page.content();
  const leak = html.match(/.{0,80}(uniform|"keypose").{0,80}/i);
  assert.equal(leak, null, `a condition id is on the page: ${leak && leak[0]}`);
  const progress = await page.textContent('#study-progress');
  await page.click(`[data-choice="${choice}"]`);
  await page.selectOption('#study-confidence', '4');
  await page.click('#study-submit');
  await page.waitForFunction((p) => document.querySelector('#study-progress').textContent !== p ||
                                    !document.querySelector('#study-done').hidden, progress);
  return progress;
}

test('a participant consents, answers every trial, reloads and resumes, and finishes', async () => {
  const browser = await launch();
  const problems = [];
  try {
    const page = await browser.newPage();
    watch(page, problems);
    await page.goto(base + '/');
    await page.waitForSelector('#study-consent:not([hidden])');
    assert.ok((await page.textContent('#study-instructions')).length > 20);
    await page.click('#study-start');
    await page.waitForSelector('#study-trial:not([hidden])');
    assert.match(page.url(), /[?&]token=[0-9a-f]{32}/);
    const first = await page.textContent('#study-progress');
    assert.match(first, /^Trial 1 of (\d+)$/);
    const total = Number(first.match(/of (\d+)/)[1]);
    // The figures are drawn and the song plays when asked.
    await page.waitForFunction(() => [...document.querySelectorAll('#study-player canvas.kp-canvas')]
      .filter((c) => Number(c.dataset.drawn) > 0).length === 3);
    await page.click('#study-player [data-action="play"]');
    await page.waitForFunction(() => { const a = document.querySelector('#study-player audio.kp-audio');
                                       return a && a.currentTime > 0.2; }, null, { timeout: 10000 });
    await answerCurrent(page, 'A');
    if (total > 1) {
      await page.reload();
      await page.waitForSelector('#study-trial:not([hidden])');
      assert.equal(await page.textContent('#study-progress'), `Trial 2 of ${total}`);
    }
    for (let i = 1; i < total; ++i) await answerCurrent(page, i % 2 ? 'B' : 'A');
    await page.waitForSelector('#study-done:not([hidden])');
    await page.reload();
    await page.waitForSelector('#study-done:not([hidden])');
    assert.deepEqual(problems, []);
  } finally {
    await browser.close();
  }
});
