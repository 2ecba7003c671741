// The participant's page of `keypose study serve` in headless Chromium (docs/study.md, "Serving
// the study"): consent, every trial with the player (three figures drawn, labels A / Original / B,
// the song playing), a choice, a reload that resumes; then the server is killed with SIGKILL, the
// vote sent meanwhile fails visibly and keeps the answer, the server is restarted on the same
// port and the same vote goes through; the participant finishes; SIGTERM stops the server
// cleanly. No console error or failed request outside the outage, no request outside the server.
// Usage: node study.test.mjs --cli KEYPOSE --study STUDY.json --db VOTES.sqlite --choices OUT
//          (serves the study itself; OUT gets the choices made, by trial, e.g. "A B B A")
//        node study.test.mjs --why-not  (prints why it cannot run, or nothing)
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { writeFileSync } from 'node:fs';
import { launch, whyNoBrowser } from './lib/browser.mjs';
import { serveStudy } from './lib/study_server.mjs';

if (process.argv[2] === '--why-not') {
  const why = whyNoBrowser();
  if (why) process.stdout.write(why + '\n');
  process.exit(0);
}
const args = {};
for (let i = 2; i + 1 < process.argv.length; i += 2) args[process.argv[i].replace(/^--/, '')] = process.argv[i + 1];
for (const k of ['cli', 'study', 'db', 'choices']) {
  if (!args[k]) throw new Error('usage: study.test.mjs --cli KEYPOSE --study STUDY.json --db VOTES.sqlite --choices OUT');
}

// `keypose study serve` on `port` (0: any free one); resolves once it prints its address.
function serve(port) {
  return serveStudy(args.cli, args.study, args.db, port);
}

let base = null;
let outage = false;  // while the server is down on purpose, failed requests to it are expected

function watch(page, problems) {
  page.on('console', (m) => {
    if (m.type() !== 'error' && m.type() !== 'warning') return;
    if (outage && /ERR_CONNECTION_REFUSED|ERR_CONNECTION_RESET|ERR_EMPTY_RESPONSE|Failed to load resource/.test(m.text())) return;
    problems.push(`console.${m.type()}: ${m.text()}`);
  });
  page.on('pageerror', (e) => problems.push(`uncaught: ${e.stack || e.message}`));
  page.on('requestfailed', (r) => {
    // A song still loading when the participant moves on (the player is destroyed) or reloads is
    // aborted by the browser: expected, not a failure of the server.
    const aborted = r.failure()?.errorText === 'net::ERR_ABORTED' && new URL(r.url()).pathname.startsWith('/media/');
    if (!aborted && !(outage && r.url().startsWith(base))) problems.push(`request failed: ${r.url()}: ${r.failure()?.errorText}`);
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

test('a participant consents, answers, reloads, outlives a SIGKILL of the server, and finishes', async () => {
  let server = await serve(0);
  base = server.url;
  const port = Number(new URL(base).port);
  const browser = await launch();
  const problems = [];
  const choices = [];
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
    assert.ok(total >= 3, `the test needs at least 3 trials, the study has ${total}`);
    // The figures are drawn and the song plays when asked.
    await page.waitForFunction(() => [...document.querySelectorAll('#study-player canvas.kp-canvas')]
      .filter((c) => Number(c.dataset.drawn) > 0).length === 3);
    await page.click('#study-player [data-action="play"]');
    await page.waitForFunction(() => { const a = document.querySelector('#study-player audio.kp-audio');
                                       return a && a.currentTime > 0.2; }, null, { timeout: 10000 });
    await answerCurrent(page, 'A');
    choices.push('A');
    await page.reload();
    await page.waitForSelector('#study-trial:not([hidden])');
    assert.equal(await page.textContent('#study-progress'), `Trial 2 of ${total}`);

    // SIGKILL: the vote sent while the server is down fails visibly and the answer stays.
    outage = true;
    server.child.kill('SIGKILL');
    assert.equal((await server.exited).signal, 'SIGKILL');
    await page.waitForSelector('#study-trial:not([hidden]) canvas.kp-canvas');
    await page.click('[data-choice="B"]');
    await page.click('#study-submit');
    await page.waitForFunction(() => /not recorded/.test(document.querySelector('#study-error').textContent));
    assert.equal(await page.textContent('#study-progress'), `Trial 2 of ${total}`);
    assert.equal(await page.$eval('#study-submit', (b) => b.disabled), false);

    // Restarted on the same port: the same answer, sent again, goes through.
    server = await serve(port);
    assert.equal(server.url, base);
    outage = false;
    await page.click('#study-submit');
    await page.waitForFunction((t) => document.querySelector('#study-progress').textContent === t,
                               `Trial 3 of ${total}`);
    assert.equal(await page.textContent('#study-error'), '');
    choices.push('B');
    await page.reload();
    await page.waitForSelector('#study-trial:not([hidden])');
    assert.equal(await page.textContent('#study-progress'), `Trial 3 of ${total}`);

    for (let i = 2; i < total; ++i) {
      const c = i % 2 ? 'A' : 'B';
      await answerCurrent(page, c);
      choices.push(c);
    }
    await page.waitForSelector('#study-done:not([hidden])');
    await page.reload();
    await page.waitForSelector('#study-done:not([hidden])');
    assert.deepEqual(problems, []);
  } finally {
    await browser.close();
    server.child.kill('SIGTERM');
  }
  const stopped = await server.exited;
  assert.equal(stopped.code, 0, `SIGTERM: ${JSON.stringify(stopped)}\n${server.err}`);
  assert.match(server.out, new RegExp(`^stopped {2}1 participants, ${choices.length} votes$`, 'm'));
  writeFileSync(args.choices, choices.join(' '));
});
