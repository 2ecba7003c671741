// Shared by the browser tests (tests/browser/report.test.mjs) and the load benchmark
// (bench/report_load): finds Debian's Chromium and playwright-core, launches Chromium headless so
// that a report's song plays without a sound card and without a user gesture, and hooks
// `window.keyposeReport.ready` (docs/report.md, "Test hooks") before any script of the page runs.
import { existsSync } from 'node:fs';
import { createRequire } from 'node:module';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

export const browserDir = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');
export const projectRoot = path.resolve(browserDir, '..', '..');

/// Debian's Chromium (the tests never download a browser); KEYPOSE_CHROMIUM overrides.
export const chromiumPath = process.env.KEYPOSE_CHROMIUM || '/usr/bin/chromium';

/// Why the browser tests cannot run here, or null when they can. The reason names the fix.
export function whyNoBrowser() {
  if (!existsSync(chromiumPath)) {
    return `no Chromium at ${chromiumPath} (scripts/install-deps installs Debian's chromium; ` +
           'KEYPOSE_CHROMIUM names another)';
  }
  if (!existsSync(path.join(browserDir, 'node_modules', 'playwright-core', 'package.json'))) {
    return 'playwright-core is not installed in tests/browser/node_modules ' +
           '(scripts/install-deps runs npm ci there)';
  }
  return null;
}

/// playwright-core from tests/browser/node_modules, whoever imports this module.
export function playwright() {
  const require = createRequire(path.join(browserDir, 'package.json'));
  return require('playwright-core');
}

/// Chromium's switches. Headless, no sandbox (CI runs as root), no network of its own (this
/// machine has none: background requests would fail, noisily), the song may start without a user
/// gesture, and media devices are faked (no sound card, no permission prompt). Chromium plays
/// an <audio> element without an output device, its clock advancing: the tests check that.
export const chromiumArgs = [
  '--no-sandbox',
  '--disable-gpu',
  '--autoplay-policy=no-user-gesture-required',
  '--use-fake-ui-for-media-stream',
  '--use-fake-device-for-media-stream',
  '--disable-background-networking',
  '--disable-component-update',
  '--disable-sync',
  '--disable-quic',
  '--no-first-run',
  '--no-default-browser-check',
  // A page in a background or occluded headless window must keep its timers and frames going.
  '--disable-background-timer-throttling',
  '--disable-renderer-backgrounding',
  '--disable-backgrounding-occluded-windows',
];

export async function launch() {
  return playwright().chromium.launch({
    executablePath: chromiumPath,
    headless: true,
    args: chromiumArgs,
  });
}

/// Run in the page before its own scripts: records, on `window.__keyposeTest`, the time
/// (performance.now(), ms since navigation start) at which `keyposeReport.ready` resolved, or
/// why it rejected. Works whether report.js assigns `window.keyposeReport` once or later.
export const readyHookScript = `(() => {
  const t = (window.__keyposeTest = { readyAt: null, readyError: null, assigned: 0 });
  let value;
  const watch = (v) => {
    t.assigned += 1;
    if (v && v.ready && typeof v.ready.then === 'function') {
      v.ready.then(
        () => { if (t.readyAt === null) t.readyAt = performance.now(); },
        (e) => { t.readyError = String((e && (e.stack || e.message)) || e); });
    }
  };
  Object.defineProperty(window, 'keyposeReport', {
    configurable: true, enumerable: true,
    get() { return value; },
    set(v) { value = v; watch(v); },
  });
})();`;

/// Collects everything the page says that a clean page must not: console errors and warnings,
/// uncaught exceptions, failed requests, and any request that leaves the file (the report is
/// self-contained: no network, no external script, style or font).
export function watchPage(page) {
  const problems = [];
  page.on('console', (m) => {
    if (m.type() === 'error' || m.type() === 'warning') {
      const loc = m.location();
      problems.push(`console.${m.type()}: ${m.text()}` +
                    (loc && loc.url ? ` (${shortUrl(loc.url)}:${loc.lineNumber})` : ''));
    }
  });
  page.on('pageerror', (e) => problems.push(`uncaught: ${e.stack || e.message || e}`));
  page.on('requestfailed', (r) => {
    problems.push(`request failed: ${shortUrl(r.url())}: ${r.failure()?.errorText}`);
  });
  page.on('request', (r) => {
    const scheme = r.url().split(':', 1)[0];
    if (!['file', 'data', 'blob', 'about'].includes(scheme)) {
      problems.push(`network request from a self-contained page: ${shortUrl(r.url())}`);
    }
  });
  return problems;
}

function shortUrl(u) {
  return u.startsWith('data:') ? u.slice(0, 40) + '…' : u;
}
