// The participant's page of `keypose study serve` (docs/study.md, "Serving the study"): consent,
// then each trial as the paper's Fig. 5 (A | original | B, blind, with music, the report's
// KeyposePlayer, locked: nothing on the page changes which figure a label names), a forced
// choice with an optional confidence and comment, until done. The vote carries the ids of the
// tracks the player drew under "A" and "B", which the server checks against the trial.
// Plain ES2020, no modules. The token lives in the URL (?token=) and in an HttpOnly cookie, so a
// reload resumes where the participant was.
(function () {
  'use strict';

  const $ = (id) => document.getElementById(id);
  const state = { token: null, trial: null, player: null, choice: null, busy: false, starting: false };

  function show(section) {
    for (const id of ['study-consent', 'study-trial', 'study-done']) $(id).hidden = id !== section;
  }

  function error(message) {
    $('study-error').textContent = message || '';
  }

  async function api(method, path, body) {
    const url = state.token ? path + (path.includes('?') ? '&' : '?') + 'token=' + encodeURIComponent(state.token) : path;
    const init = { method, headers: {}, credentials: 'same-origin' };
    if (body !== undefined) {
      init.headers['Content-Type'] = 'application/json';
      init.body = JSON.stringify(body);
    }
    const res = await fetch(url, init);
    let json = null;
    try { json = await res.json(); } catch (e) { json = null; }
    return { status: res.status, json };
  }

  function rememberToken(token) {
    state.token = token;
    const u = new URL(window.location.href);
    u.searchParams.set('token', token);
    window.history.replaceState(null, '', u.toString());
  }

  function setChoice(choice) {
    state.choice = choice;
    for (const b of document.querySelectorAll('[data-choice]')) {
      b.setAttribute('aria-pressed', String(b.dataset.choice === choice));
    }
    $('study-submit').disabled = !choice;
  }

  function showTrial(t) {
    state.trial = t;
    if (state.player) { state.player.destroy(); state.player = null; }
    $('study-progress').textContent = 'Trial ' + (t.index + 1) + ' of ' + t.total;
    $('study-question').textContent = t.question;
    const holder = $('study-player');
    holder.textContent = '';
    state.player = window.KeyposePlayer.create(holder, t.player, { locked: true });
    setChoice(null);
    $('study-confidence').value = '';
    $('study-comment').value = '';
    show('study-trial');
  }

  // The vote's `shown`: the id of the track the player draws under the label "A", and under "B",
  // read from the player's own views (what it draws), never from the trial's data. Null when a
  // label is not on exactly one drawn figure.
  function shownTracks() {
    if (!state.player) return null;
    const shown = {};
    for (const v of state.player.shown()) {
      if (v.label !== 'A' && v.label !== 'B') continue;
      if (shown[v.label] !== undefined || v.track === null || v.pose === null) return null;
      shown[v.label] = v.track;
    }
    return shown.A !== undefined && shown.B !== undefined ? shown : null;
  }

  // While a vote is on its way, the answer it carries cannot be changed.
  function setAnswering(on) {
    for (const b of document.querySelectorAll('[data-choice]')) b.disabled = on;
    $('study-confidence').disabled = on;
    $('study-comment').disabled = on;
    $('study-submit').disabled = on || !state.choice;
  }

  async function next() {
    const r = await api('GET', '/api/trial');
    if (r.status === 403) { show('study-consent'); return; }
    if (r.status !== 200 || !r.json) { error((r.json && r.json.error) || 'The server did not answer (' + r.status + ').'); return; }
    error('');
    if (r.json.done) {
      if (state.player) { state.player.destroy(); state.player = null; }
      show('study-done');
      return;
    }
    showTrial(r.json);
  }

  // Once: a double click on the consent button must not make two participants (each takes a
  // participant number, and the numbers counterbalance the sides).
  async function start() {
    if (state.starting) return;
    state.starting = true;
    $('study-start').disabled = true;
    try {
      const r = await api('POST', '/api/participants', { consent: true });
      if (r.status !== 201 || !r.json) { error((r.json && r.json.error) || 'Could not start (' + r.status + ').'); return; }
      rememberToken(r.json.token);
      await next();
    } finally {
      state.starting = false;
      $('study-start').disabled = false;
    }
  }

  async function submit(ev) {
    ev.preventDefault();
    if (!state.trial || !state.choice || state.busy) return;
    const shown = shownTracks();
    if (!shown) {
      error('The figures are not drawn yet: please wait a moment and submit again.');
      return;
    }
    state.busy = true;
    setAnswering(true);
    const conf = $('study-confidence').value;
    const comment = $('study-comment').value;
    try {
      const r = await api('POST', '/api/vote', {
        token: state.token, trial: state.trial.index, choice: state.choice, shown,
        confidence: conf ? Number(conf) : null, comment: comment || null,
      });
      if (r.status === 409 && r.json && r.json.status === 'mismatch') {
        // The figures drawn were not the trial's: nothing was stored. Show the trial afresh.
        await next();
        error((r.json.error || 'The figures shown did not match the trial.') +
              ' The trial was loaded again: please answer it again.');
      } else if (r.status === 200 || r.status === 409) {
        // 409: answered before (another tab); the first answer stands, go on.
        await next();
      } else {
        error((r.json && r.json.error) || 'The vote was not recorded (' + r.status + ').');
      }
    } catch (e) {
      error('The vote was not recorded: ' + e.message + '. Please try again.');
    } finally {
      state.busy = false;
      setAnswering(false);
    }
  }

  async function init() {
    const t = new URL(window.location.href).searchParams.get('token');
    if (t) state.token = t;
    const s = await api('GET', '/api/study');
    if (s.json) {
      $('study-instructions').textContent = s.json.instructions || '';
    }
    $('study-start').addEventListener('click', () => { start().catch((e) => error(e.message)); });
    for (const b of document.querySelectorAll('[data-choice]')) {
      b.addEventListener('click', () => setChoice(b.dataset.choice));
    }
    $('study-form').addEventListener('submit', (ev) => { submit(ev).catch((e) => error(e.message)); });
    const who = await api('GET', '/api/session');
    if (who.status === 200 && who.json && who.json.participant) {
      await next();
    } else {
      state.token = null;  // a stale token in the URL: start afresh
      show('study-consent');
    }
  }

  window.keyposeStudy = state;
  init().catch((e) => error(e.message));
})();
