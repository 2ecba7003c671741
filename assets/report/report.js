// keypose report: builds report.html from its data block (docs/report.md, "keypose-report/1").
// Plain ES2020, no dependencies; uses window.KeyposePlayer (player.js) for the player and its
// array decoder.
(function () {
  'use strict';

  const SVG_NS = 'http://www.w3.org/2000/svg';
  const report = { ready: null, player: null, data: null, errors: [], timings_ms: {} };
  let resolveReady;
  report.ready = new Promise((resolve) => { resolveReady = resolve; });
  window.keyposeReport = report;

  // ---------------------------------------------------------------------------------------------
  // Helpers.

  function decode(value) {
    return window.KeyposePlayer.decode(value);
  }

  function el(tag, attrs, children) {
    const e = document.createElement(tag);
    if (attrs) {
      for (const k in attrs) {
        const v = attrs[k];
        if (v === false || v === null || v === undefined) continue;
        if (k === 'text') e.textContent = v;
        else if (k === 'html') e.innerHTML = v;
        else e.setAttribute(k, v);
      }
    }
    if (children) for (const c of children) if (c) e.appendChild(typeof c === 'string' ? document.createTextNode(c) : c);
    return e;
  }

  function svgEl(tag, attrs) {
    const e = document.createElementNS(SVG_NS, tag);
    if (attrs) for (const k in attrs) e.setAttribute(k, attrs[k]);
    return e;
  }

  function esc(s) {
    return String(s).replace(/[&<>"']/g, (c) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;', "'": '&#39;' })[c]);
  }

  function isNum(x) {
    return typeof x === 'number' && Number.isFinite(x);
  }

  /** A number with `digits` decimals; "—" when absent. */
  function fmt(x, digits) {
    if (!isNum(x)) return '—';
    return x.toFixed(digits === undefined ? 3 : digits);
  }

  function fmtInt(x) {
    return isNum(x) ? Math.round(x).toLocaleString('en-US') : '—';
  }

  function fmtValue(v) {
    if (v === null || v === undefined) return '—';
    if (typeof v === 'boolean') return v ? 'yes' : 'no';
    if (typeof v === 'number') return Number.isInteger(v) ? String(v) : String(+v.toPrecision(6));
    if (Array.isArray(v)) return v.length ? v.map(fmtValue).join(', ') : '—';
    if (typeof v === 'object') return Object.keys(v).map((k) => k + ': ' + fmtValue(v[k])).join('; ');
    return String(v) === '' ? '—' : String(v);
  }

  function niceStep(span, count) {
    const raw = span / Math.max(1, count);
    const p = Math.pow(10, Math.floor(Math.log10(raw)));
    const m = raw / p;
    return (m < 1.5 ? 1 : m < 3.5 ? 2 : m < 7.5 ? 5 : 10) * p;
  }

  function decimalsFor(step) {
    return Math.max(0, Math.min(6, -Math.floor(Math.log10(step) + 1e-9)));
  }

  function quantile(values, q) {
    if (values.length === 0) return NaN;
    const s = Float64Array.from(values).sort();
    return s[Math.min(s.length - 1, Math.max(0, Math.round(q * (s.length - 1))))];
  }

  const nextTask = () => new Promise((resolve) => setTimeout(resolve, 0));

  // Colour along time: a perceptual ramp (viridis-like, its too-light end left out).
  const RAMP = [[68, 1, 84], [72, 40, 120], [62, 74, 137], [49, 104, 142], [38, 130, 142],
    [31, 158, 137], [53, 183, 121], [110, 206, 88], [181, 222, 43]];
  function rampColour(u) {
    u = Math.min(1, Math.max(0, u)) * (RAMP.length - 1);
    const i = Math.min(RAMP.length - 2, Math.floor(u));
    const f = u - i;
    const c = RAMP[i].map((v, k) => Math.round(v + (RAMP[i + 1][k] - v) * f));
    return 'rgb(' + c.join(',') + ')';
  }
  const RAMP_CSS = 'linear-gradient(90deg,' + RAMP.map((c, i) => 'rgb(' + c.join(',') + ') ' + ((i / (RAMP.length - 1)) * 100).toFixed(0) + '%').join(',') + ')';

  // ---------------------------------------------------------------------------------------------
  // Page structure.

  const SECTIONS = [
    { id: 'summary', tag: '', title: 'Summary', blurb: '' },
    { id: 'timeline', tag: 'Fig. 1', title: 'Motion energy, beats and keyposes',
      blurb: 'Global energy E<sub>G</sub> and local energy E<sub>L</sub> (relative to the body centre) with their thresholds; ' +
        'pause candidates are local minima below a threshold, and a beat with a candidate near it is a keypose. ' +
        'Wheel to zoom, drag to pan, double-click to reset; click to move the player there.' },
    { id: 'sync', tag: 'Evidence', title: 'Do the pauses follow the beat?',
      blurb: 'Beyond the paper, which assumes it: where the pauses fall within the beat and within the bar (bars: the share of pauses per phase; dashed: ' +
        'the level if their phases were uniform, i.e. chance; the bar starts at a beat the analysis counts from, not at a downbeat), how strongly the motion energy locks to the beat and to the bar over the take, ' +
        'and the clock between motion and song (docs/method.md, “Sync” and “Keypose evidence”).' },
    { id: 'gallery', tag: 'Fig. 1', title: 'The keyposes',
      blurb: 'Each keypose seen from the front with its heading removed, all at the same scale. Click one to show it in the player.' },
    { id: 'vocabulary', tag: 'Beyond the paper', title: 'Pose vocabulary',
      blurb: 'The keyposes clustered into recurring pose classes (average linkage on the RMS per-marker distance in the PCA’s pose space; docs/method.md §8). ' +
        'Each class shows its exemplar (the medoid) in front of its members, drawn faint; the strip below colours every beat by the class of its keypose (blank: no keypose). ' +
        'Bar positions count from the first beat the analysis counts, not from a downbeat.' },
    { id: 'latent', tag: 'Figs. 2–4', title: 'Low-dimensional representation',
      blurb: 'The first three latent coordinates z1, z2, z3. Drag to rotate, double-click to reset.' },
    { id: 'tables', tag: 'Table 1', title: 'Contribution ratios and reconstruction errors',
      blurb: 'ρ(d): share of the pose variance in the first d principal components of each basis. Errors are those of the d-dimensional reconstruction.' },
    { id: 'player', tag: 'Fig. 5', title: 'The original between its reconstructions',
      blurb: 'Keys: space play/pause, ←/→ one frame, K/J next/previous keypose. Drag a view to turn the camera.' },
  ];

  function buildShells(main) {
    const shells = {};
    for (const s of SECTIONS) {
      let section = document.getElementById(s.id);
      if (!section) {
        section = el('section', { id: s.id, class: 'card', 'aria-labelledby': s.id + '-heading' });
        main.appendChild(section);
      }
      section.classList.add('card');
      const h = el('h2', { id: s.id + '-heading' });
      if (s.tag) h.appendChild(el('span', { class: 'fig-tag', text: s.tag }));
      h.appendChild(document.createTextNode(s.title));
      section.appendChild(h);
      if (s.blurb) section.appendChild(el('p', { class: 'blurb', html: s.blurb }));
      const body = el('div', { class: 'section-body' });
      section.appendChild(body);
      shells[s.id] = body;
    }
    return shells;
  }

  function note(host, text, cls) {
    host.appendChild(el('p', { class: 'note' + (cls ? ' ' + cls : ''), text }));
  }

  // ---------------------------------------------------------------------------------------------
  // Summary.

  function drawSummary(host, data) {
    const r = data.result || {};
    const tl = data.timeline || {};
    const motion = (r.input && r.input.motion) || {};
    const audio = (r.input && r.input.audio) || {};
    const pca = r.pca || {};
    const d = r.dim;
    const rho = (b) => (b && Array.isArray(b.contribution) && isNum(d) && d >= 1 && d <= b.contribution.length ? b.contribution[d - 1] : null);
    const duration = isNum(motion.duration_s) ? motion.duration_s : isNum(r.frames) && isNum(r.rate_hz) ? r.frames / r.rate_hz : null;
    const stats = [
      ['Duration', fmt(duration, 1) + ' s', fmtInt(r.frames) + ' frames at ' + fmtValue(r.rate_hz) + ' Hz'],
      ['Markers', fmtInt(motion.markers), (data.skeleton && data.skeleton.bones && data.skeleton.bones.length ? data.skeleton.bones.length + ' bones' : 'no bones') +
        (isNum(motion.valid_frames) && isNum(r.frames) ? ' · ' + fmt((100 * motion.valid_frames) / Math.max(1, r.frames), 1) + ' % valid' : '')],
      ['Tempo', fmt(r.tempo_bpm, 1) + ' bpm', 'confidence ' + fmt(r.beat_confidence, 2)],
      ['Beats', fmtInt((r.beats_s || []).length), 'in the motion'],
      ['Pause candidates', fmtInt((r.candidates || tl.candidates || []).length), 'energy minima below threshold'],
      ['Keyposes', fmtInt((r.keyposes || tl.keyposes || []).length), 'window ±' + fmt(r.keypose_selection && r.keypose_selection.window_s, 2) + ' s'],
      ['Pose space', fmtValue(r.pose_space), 'd = ' + fmtValue(d)],
      ['ρ(' + (isNum(d) ? d : 'd') + ') of the keypose basis', fmt(rho(pca.keypose), 3), 'uniform ' + fmt(rho(pca.uniform), 3) + ' · all ' + fmt(rho(pca.all_frames), 3)],
    ];
    host.appendChild(el('p', { class: 'summary-title', text: data.title || motion.source || 'keypose report' }));
    const grid = el('div', { class: 'stats' });
    for (const [label, value, sub] of stats) {
      grid.appendChild(el('div', { class: 'stat' }, [
        el('div', { class: 'stat-label', text: label }),
        el('div', { class: 'stat-value', text: value }),
        el('div', { class: 'stat-sub', text: sub }),
      ]));
    }
    host.appendChild(grid);
    const facts = [];
    if (motion.source) facts.push('Motion: ' + motion.source + (motion.format ? ' (' + motion.format + ')' : ''));
    if (audio.path) facts.push('Song: ' + audio.path + (isNum(audio.offset_s) ? ', song time of frame 0: ' + fmt(audio.offset_s, 3) + ' s' : ''));
    if (facts.length) host.appendChild(el('p', { class: 'facts', text: facts.join(' · ') }));
    const warnings = Array.isArray(r.warnings) ? r.warnings : [];
    if (warnings.length) {
      const box = el('div', { class: 'warnings', role: 'note' }, [el('strong', { text: warnings.length === 1 ? 'Warning' : warnings.length + ' warnings' })]);
      const ul = el('ul');
      for (const w of warnings) ul.appendChild(el('li', { text: String(w) }));
      box.appendChild(ul);
      host.appendChild(box);
    }
    host.setAttribute('data-drawn', String(stats.length));
  }

  // ---------------------------------------------------------------------------------------------
  // Evidence: the pauses' phases, the locks over the take, the sync.

  /** A histogram of phases over one cycle ([−½, ½) cycles) with the chance level. */
  function phaseHistogram(stats, opts) {
    const W = 420, H = 190, L = 44, R = 12, T = 22, B = 36;
    const svg = svgEl('svg', { viewBox: '0 0 ' + W + ' ' + H, class: 'phase-plot', role: 'img', 'aria-label': opts.title });
    const counts = (stats && Array.isArray(stats.histogram)) ? stats.histogram : [];
    const n = counts.reduce((a, b) => a + b, 0);
    const bins = counts.length;
    svg.appendChild(svgEl('text', { x: L, y: 14, class: 'plot-title' })).textContent = opts.title;
    if (!n || !bins) {
      svg.appendChild(svgEl('text', { x: W / 2, y: H / 2, 'text-anchor': 'middle', class: 'plot-note' })).textContent = 'no pauses';
      return { svg, drawn: 0 };
    }
    const shares = counts.map((c) => c / n);
    const chance = 1 / bins;
    const top = Math.max(chance * 1.6, ...shares) * 1.08;
    const x = (i) => L + ((W - L - R) * i) / bins;
    const y = (v) => T + (H - T - B) * (1 - v / top);
    let drawn = 0;
    for (let i = 0; i < bins; i++) {
      const r = svgEl('rect', { x: x(i) + 0.5, y: y(shares[i]), width: Math.max(0.5, x(i + 1) - x(i) - 1), height: y(0) - y(shares[i]), class: 'phase-bar' });
      const tip = svgEl('title');
      const lo = -0.5 + i / bins, hi = lo + 1 / bins;
      tip.textContent = (opts.unit(lo)) + ' … ' + opts.unit(hi) + ': ' + counts[i] + ' pauses (' + (100 * shares[i]).toFixed(1) + ' %)';
      r.appendChild(tip);
      svg.appendChild(r);
      drawn++;
    }
    svg.appendChild(svgEl('line', { x1: L, x2: W - R, y1: y(chance), y2: y(chance), class: 'phase-chance' }));
    const ct = svgEl('text', { x: W - R, y: y(chance) - 4, 'text-anchor': 'end', class: 'plot-note' });
    ct.textContent = 'chance ' + (100 * chance).toFixed(1) + ' %';
    svg.appendChild(ct);
    svg.appendChild(svgEl('line', { x1: L, x2: W - R, y1: y(0), y2: y(0), class: 'axis' }));
    for (const tick of opts.ticks) {
      const xx = L + (W - L - R) * (tick.at + 0.5);
      svg.appendChild(svgEl('line', { x1: xx, x2: xx, y1: y(0), y2: y(0) + 4, class: 'axis' }));
      const t = svgEl('text', { x: xx, y: y(0) + 16, 'text-anchor': 'middle', class: 'tick' });
      t.textContent = tick.label;
      svg.appendChild(t);
    }
    const yl = svgEl('text', { x: 10, y: (T + H - B) / 2, transform: 'rotate(-90 10 ' + (T + H - B) / 2 + ')', 'text-anchor': 'middle', class: 'tick' });
    yl.textContent = 'share of pauses';
    svg.appendChild(yl);
    if (isNum(stats.resultant_length)) {
      const st = svgEl('text', { x: L + 4, y: T + 12, class: 'plot-note' });
      st.textContent = 'R = ' + fmt(stats.resultant_length, 2) + ', Rayleigh p = ' + fmtP(stats.rayleigh_p);
      svg.appendChild(st);
    }
    return { svg, drawn };
  }

  function fmtP(p) {
    if (!isNum(p)) return '—';
    if (p === 0) return '0';
    return p >= 0.001 ? p.toPrecision(2) : p.toExponential(1);
  }

  /** Locks per window over the take: beat and bar, 0–1. */
  function lockPlot(sync) {
    const W = 860, H = 170, L = 44, R = 12, T = 22, B = 30;
    const svg = svgEl('svg', { viewBox: '0 0 ' + W + ' ' + H, class: 'lock-plot', role: 'img', 'aria-label': 'Lock to the beat and to the bar over the take' });
    const ws = Array.isArray(sync.windows) ? sync.windows : [];
    svg.appendChild(svgEl('text', { x: L, y: 14, class: 'plot-title' })).textContent =
      'Energy lock per window' + (ws.length ? ' (' + fmt(ws[0].end_s - ws[0].start_s, 0) + ' s)' : '') +
      ': the beat, and the bar of ' + sync.beats_per_bar + ' beats';
    if (!ws.length) return { svg, drawn: 0 };
    const t1 = Math.max(...ws.map((w) => w.end_s));
    const x = (t) => L + ((W - L - R) * t) / Math.max(1e-9, t1);
    const y = (v) => T + (H - T - B) * (1 - v);
    for (const v of [0, 0.5, 1]) {
      svg.appendChild(svgEl('line', { x1: L, x2: W - R, y1: y(v), y2: y(v), class: v ? 'grid' : 'axis' }));
      const t = svgEl('text', { x: L - 6, y: y(v) + 4, 'text-anchor': 'end', class: 'tick' });
      t.textContent = String(v);
      svg.appendChild(t);
    }
    const step = niceStep(t1, 8);
    for (let t = 0; t <= t1 + 1e-9; t += step) {
      const tt = svgEl('text', { x: x(t), y: H - 10, 'text-anchor': 'middle', class: 'tick' });
      tt.textContent = t.toFixed(decimalsFor(step)) + ' s';
      svg.appendChild(tt);
    }
    let lx = W - R - 170;
    for (const [text, cls] of [['the beat', 'lock-beat'], ['the bar', 'lock-bar']]) {
      svg.appendChild(svgEl('line', { x1: lx, x2: lx + 18, y1: 10, y2: 10, class: cls }));
      const t = svgEl('text', { x: lx + 22, y: 14, class: 'tick' });
      t.textContent = text;
      svg.appendChild(t);
      lx += 85;
    }
    let drawn = 0;
    for (const [key, cls] of [['lock_beat', 'lock-beat'], ['lock_bar', 'lock-bar']]) {
      let d = '';
      for (const w of ws) {
        if (!isNum(w[key])) continue;
        d += (d ? 'L' : 'M') + x((w.start_s + w.end_s) / 2).toFixed(1) + ' ' + y(w[key]).toFixed(1);
        drawn++;
      }
      svg.appendChild(svgEl('path', { d, class: cls }));
    }
    return { svg, drawn };
  }

  function drawSync(host, data) {
    const r = data.result || {};
    const s = r.sync;
    const e = r.keypose_evidence;
    if (!s || !e) {
      note(host, 'This analysis has no sync measurement (written by an older keypose).');
      host.setAttribute('data-drawn', '0');
      return;
    }
    const pct = (x) => (isNum(x) ? (100 * x).toFixed(0) + ' %' : '—');
    const verdict = el('div', { class: 'verdict ' + (e.locked ? 'locked' : 'not-locked'), role: 'note' });
    const lag = s.lead_lag_ms;
    const lagText = isNum(lag) ? (Math.abs(lag) < 0.5 ? 'on the beat' : Math.abs(lag).toFixed(0) + ' ms ' + (lag < 0 ? 'before' : 'after') + ' the beat') : '—';
    const signedMs = (x) => (Math.abs(x) < 0.5 ? '0' : (x > 0 ? '+' : '') + x.toFixed(0)) + ' ms';
    let words;
    if (e.locked) {
      words = 'The keyposes are beat-locked: ' + pct(e.observed_share) + ' of the beats have a pause within ±' + fmt(e.window_s, 2) +
        ' s, where ' + pct(e.chance_share) + ' would by chance (exact binomial p = ' + fmtP(e.p_value) + '). On average the pauses come ' + lagText + '.';
    } else {
      words = 'The keyposes are not beat-locked beyond chance: ' + pct(e.observed_share) + ' of the beats have a pause within ±' + fmt(e.window_s, 2) +
        ' s, and ' + pct(e.chance_share) + ' would by chance (p = ' + fmtP(e.p_value) + ').';
      if (isNum(s.lock_bar_p) && s.lock_bar_p < 0.001 && s.lock_bar > s.lock_beat) {
        words += ' The motion follows a bar of ' + s.beats_per_bar + ' beats (lock ' + fmt(s.lock_bar, 2) + ') rather than the beat (lock ' +
          fmt(s.lock_beat, 2) + '): read the keyposes as moments of the bar.';
      }
      words += ' Try: check the song and its offset (--audio-offset-s; --sync auto estimates it), --window-centre dancer, or a wider --window-s.';
    }
    verdict.appendChild(el('strong', { text: e.locked ? 'Beat-locked. ' : 'Not beat-locked. ' }));
    verdict.appendChild(document.createTextNode(words));
    host.appendChild(verdict);

    const plots = el('div', { class: 'phase-plots' });
    const period = s.beat_period_s;
    const ms = (c, per) => (isNum(per) ? (c * per * 1000).toFixed(0) + ' ms' : c.toFixed(2));
    const beatPlot = phaseHistogram(s.pauses_beat, {
      title: 'Pauses around the beat',
      unit: (c) => ms(c, period),
      ticks: [{ at: -0.5, label: '−½ beat' }, { at: -0.25, label: '−¼' }, { at: 0, label: 'beat' }, { at: 0.25, label: '+¼' }, { at: 0.5, label: '+½' }],
    });
    const m = s.beats_per_bar || 1;
    // Phase 0 is the bar's first beat (as counted, not a downbeat); beat k + 1 of the bar at
    // k / m, taken into [−½, ½).
    const barTicks = [];
    for (let k = 0; k < m; k++) {
      let at = k / m;
      if (at >= 0.5) at -= 1;
      const label = 'beat ' + (k + 1);
      barTicks.push({ at, label });
      if (at === -0.5) barTicks.push({ at: 0.5, label });
    }
    const barPlot = phaseHistogram(s.pauses_bar, {
      title: 'Pauses around the bar of ' + m + ' beats',
      unit: (c) => ms(c, isNum(period) ? period * m : NaN),
      ticks: barTicks,
    });
    plots.appendChild(beatPlot.svg);
    plots.appendChild(barPlot.svg);
    host.appendChild(plots);
    const locks = lockPlot(s);
    host.appendChild(locks.svg);

    const rows = [
      ['Keyposes / beats', fmtInt(e.hits) + ' / ' + fmtInt(e.beats) + ' = ' + pct(e.observed_share), 'chance ' + pct(e.chance_share) + ', p = ' + fmtP(e.p_value)],
      ['Lock to the beat', fmt(s.lock_beat, 2), 'Rayleigh p = ' + fmtP(s.lock_beat_p)],
      ['Lock to the bar', fmt(s.lock_bar, 2) + ' (' + s.beats_per_bar + ' beats)', 'Rayleigh p = ' + fmtP(s.lock_bar_p)],
      ['Pauses: lead / lag', isNum(lag) ? signedMs(lag) : '—',
        'R = ' + fmt(s.pauses_beat && s.pauses_beat.resultant_length, 2) + ', p = ' + fmtP(s.pauses_beat && s.pauses_beat.rayleigh_p)],
      ['Tempo', fmt(r.tempo_bpm, 1) + ' BPM', isNum(r.tempo_music_bpm) && Math.abs(r.tempo_music_bpm - r.tempo_bpm) > 0.05
        ? 'the music alone: ' + fmt(r.tempo_music_bpm, 1) + ' BPM' : 'the music\'s own level'],
      ['Sync (' + s.mode + ')', s.applied ? 'applied: offset ' + signedMs(s.offset_change_ms) + ', drift ' +
        (s.drift_ppm >= 0 ? '+' : '') + fmt(s.drift_ppm, 0) + ' ppm' : 'not applied', s.decision || ''],
    ];
    if (r.tempo_choice && r.tempo_choice.reason) rows.push(['Beat level', fmtValue(r.tempo_choice.level), r.tempo_choice.reason]);
    const al = r.alignment;
    if (al) {
      const bas = (v) => (isNum(v) ? fmt(v, 3) : 'undefined');
      rows.push(['Beat Align Score', 'FACT ' + bas(al.bas_fact) + ', Bailando ' + bas(al.bas_bailando),
        'at ' + fmt(al.score_rate_hz, 0) + ' Hz, ' + fmtInt(al.motion_beats_fact) + ' motion beats (FACT), ' +
        fmtInt(al.music_beats_fact) + ' music beats; docs/method.md "Alignment scores"']);
    }
    host.appendChild(el('div', { class: 'table-scroll' }, [table(null, rows, 'table1 evidence-table')]));
    host.setAttribute('data-drawn', String(beatPlot.drawn + barPlot.drawn + locks.drawn));
  }

  // ---------------------------------------------------------------------------------------------
  // Fig. 1: the timeline.

  function drawTimeline(host, data, hooks) {
    const tl = data.timeline;
    if (!tl || !(tl.frames > 0) || !(tl.rate_hz > 0)) {
      note(host, 'Energy curves not available.', 'na');
      return;
    }
    const n = tl.frames;
    const rate = tl.rate_hz;
    const curves = [
      { key: 'global', values: decode(tl.energy_global), threshold: tl.threshold_global, name: 'G', cls: 'eg' },
      { key: 'local', values: decode(tl.energy_local), threshold: tl.threshold_local, name: 'L', cls: 'el' },
    ];
    const valid = decode(tl.valid);
    const beats = (tl.beats_s || []).filter(isNum).slice().sort((a, b) => a - b);
    const candidates = (tl.candidates || []).filter((c) => isNum(c.time_s)).slice().sort((a, b) => a.time_s - b.time_s);
    const keyposes = (tl.keyposes || []).filter((k) => isNum(k.time_s)).slice().sort((a, b) => a.time_s - b.time_s);
    const duration = Math.max((n - 1) / rate, 1 / rate);
    const minSpan = Math.min(duration, Math.max(0.25, 16 / rate));

    // Robust vertical scale: most of the curve and its threshold, spikes clipped at the top.
    for (const c of curves) {
      const sample = [];
      const stride = Math.max(1, Math.floor(n / 20000));
      if (c.values) {
        for (let i = 0; i < n; i += stride) {
          const v = c.values[i];
          if (Number.isFinite(v) && (!valid || valid[i])) sample.push(v);
        }
      }
      let top = sample.length ? quantile(sample, 0.995) * 1.1 : 1;
      if (isNum(c.threshold)) top = Math.max(top, c.threshold * 2);
      if (!(top > 0)) top = 1;
      c.step = niceStep(top, 4);
      c.top = Math.ceil(top / c.step - 1e-9) * c.step;
    }

    // Runs of invalid frames, shaded.
    const invalidRuns = [];
    if (valid) {
      for (let i = 0; i < n;) {
        if (valid[i]) { i++; continue; }
        let j = i;
        while (j + 1 < n && !valid[j + 1]) j++;
        invalidRuns.push([i / rate, (j + 1) / rate]);
        i = j + 1;
      }
    }

    // Legend (HTML, so that the only <svg> of the section is the plot).
    const legend = el('div', { class: 'legend' });
    const item = (cls, html) => legend.appendChild(el('span', { class: 'legend-item' }, [el('span', { class: 'swatch ' + cls }), el('span', { html })]));
    item('sw-eg', 'E<sub>G</sub> global energy');
    item('sw-el', 'E<sub>L</sub> local energy');
    item('sw-threshold', 'threshold');
    item('sw-beat', 'beat');
    item('sw-candidate', 'pause candidate');
    item('sw-keypose', 'keypose');
    if (invalidRuns.length) item('sw-invalid', 'invalid frames');
    item('sw-cursor', 'player time');
    host.appendChild(legend);

    const wrap = el('div', { class: 'timeline-wrap' });
    host.appendChild(wrap);
    const svg = svgEl('svg', { class: 'timeline-plot', role: 'img', 'aria-label': 'Energies, beats, pause candidates and keyposes over time', 'data-drawn': '0' });
    wrap.appendChild(svg);
    const tooltip = el('div', { class: 'tooltip', id: 'timeline-tooltip', role: 'tooltip', hidden: '' });
    wrap.appendChild(tooltip);
    const readout = el('div', { class: 'timeline-readout', text: '' });
    host.appendChild(readout);

    const M = { left: 62, right: 18, top: 8, strip: 22, panel: 128, gap: 18, bottom: 34 };
    const height = M.top + M.strip + 2 * M.panel + M.gap + M.bottom + 4;
    svg.setAttribute('height', String(height));
    const panelTop = [M.top + M.strip + 4, M.top + M.strip + 4 + M.panel + M.gap];
    const defs = svgEl('defs');
    svg.appendChild(defs);
    const clipRects = [];
    for (let p = 0; p < 2; p++) {
      const cp = svgEl('clipPath', { id: 'kp-timeline-clip-' + p });
      const rect = svgEl('rect', { x: '0', y: '0', width: '10', height: String(M.panel) });
      cp.appendChild(rect);
      defs.appendChild(cp);
      clipRects.push(rect);
    }
    const stripClip = svgEl('clipPath', { id: 'kp-timeline-clip-strip' });
    const stripRect = svgEl('rect', { x: '0', y: String(M.top - 2), width: '10', height: String(M.strip + 4) });
    stripClip.appendChild(stripRect);
    defs.appendChild(stripClip);

    const layers = {};
    for (const name of ['frame', 'content', 'axes', 'cursor', 'hover']) {
      layers[name] = svgEl('g', { class: 'layer-' + name });
      svg.appendChild(layers[name]);
    }
    const cursor = svgEl('line', { class: 'cursor', x1: '0', x2: '0', y1: String(M.top), y2: String(panelTop[1] + M.panel), visibility: 'hidden' });
    layers.cursor.appendChild(cursor);
    const hoverLine = svgEl('line', { class: 'hover-line', x1: '0', x2: '0', y1: String(M.top), y2: String(panelTop[1] + M.panel), visibility: 'hidden' });
    layers.hover.appendChild(hoverLine);

    let width = 0;
    let plotW = 0;
    let t0 = 0;
    let t1 = duration;
    let cursorTime = null;

    const xOf = (t) => ((t - t0) / (t1 - t0)) * plotW;
    const tOf = (x) => t0 + (x / plotW) * (t1 - t0);
    const yOf = (c, v, p) => panelTop[p] + M.panel - (Math.min(v, c.top) / c.top) * M.panel;

    function curvePath(c, p) {
      const vals = c.values;
      if (!vals) return { d: '', count: 0 };
      const out = [];
      let count = 0;
      let pen = false;
      const spp = ((t1 - t0) * rate) / plotW;  // samples per pixel column
      if (spp <= 2) {
        const i0 = Math.max(0, Math.floor(t0 * rate) - 1);
        const i1 = Math.min(n - 1, Math.ceil(t1 * rate) + 1);
        for (let i = i0; i <= i1; i++) {
          const v = vals[i];
          if (!Number.isFinite(v) || (valid && !valid[i])) { pen = false; continue; }
          out.push((pen ? 'L' : 'M') + (M.left + xOf(i / rate)).toFixed(1) + ' ' + yOf(c, v, p).toFixed(1));
          if (pen) count++;
          pen = true;
        }
      } else {
        // Min and max of each pixel column, in the order they occur: 72 000 samples stay fast.
        const cols = Math.ceil(plotW);
        let ia = Math.max(0, Math.ceil(t0 * rate));
        for (let col = 0; col < cols; col++) {
          const ib = Math.min(n, Math.ceil(tOf(col + 1) * rate));
          let lo = Infinity, hi = -Infinity, ilo = -1, ihi = -1;
          for (let i = ia; i < ib; i++) {
            const v = vals[i];
            if (!Number.isFinite(v) || (valid && !valid[i])) continue;
            if (v < lo) { lo = v; ilo = i; }
            if (v > hi) { hi = v; ihi = i; }
          }
          ia = Math.max(ia, ib);
          if (ilo < 0) { pen = false; continue; }
          const x = (M.left + col + 0.5).toFixed(1);
          const first = ilo <= ihi ? lo : hi;
          const second = ilo <= ihi ? hi : lo;
          out.push((pen ? 'L' : 'M') + x + ' ' + yOf(c, first, p).toFixed(1));
          if (pen) count++;
          if (second !== first) {
            out.push('L' + x + ' ' + yOf(c, second, p).toFixed(1));
            count++;
          }
          pen = true;
        }
      }
      return { d: out.join(''), count };
    }

    const lowerBound = (arr, t, key) => {
      let lo = 0, hi = arr.length;
      while (lo < hi) {
        const mid = (lo + hi) >> 1;
        if ((key ? arr[mid][key] : arr[mid]) < t) lo = mid + 1;
        else hi = mid;
      }
      return lo;
    };

    function render() {
      const started = performance.now();
      width = Math.max(320, wrap.clientWidth);
      plotW = width - M.left - M.right;
      svg.setAttribute('width', String(width));
      svg.setAttribute('viewBox', '0 0 ' + width + ' ' + height);
      clipRects.forEach((r, p) => {
        r.setAttribute('x', String(M.left));
        r.setAttribute('y', String(panelTop[p]));
        r.setAttribute('width', String(plotW));
      });
      stripRect.setAttribute('width', String(plotW + 8));
      stripRect.setAttribute('x', String(M.left - 4));
      let drawn = 0;
      const parts = [];
      const frame = [];

      // Panels: background, grid, axis labels.
      for (let p = 0; p < 2; p++) {
        const c = curves[p];
        const y0 = panelTop[p];
        frame.push('<rect class="plot-bg" x="' + M.left + '" y="' + y0 + '" width="' + plotW + '" height="' + M.panel + '"/>');
        const dec = decimalsFor(c.step);
        for (let v = 0; v <= c.top + 1e-9; v += c.step) {
          const y = yOf(c, v, p).toFixed(1);
          frame.push('<line class="grid" x1="' + M.left + '" x2="' + (M.left + plotW) + '" y1="' + y + '" y2="' + y + '"/>');
          frame.push('<text class="tick-label" x="' + (M.left - 6) + '" y="' + y + '" dy="0.32em" text-anchor="end">' + v.toFixed(dec) + '</text>');
        }
        const ym = y0 + M.panel / 2;
        frame.push('<text class="axis-title" transform="translate(14 ' + ym + ') rotate(-90)" text-anchor="middle">E<tspan baseline-shift="sub" font-size="75%">' + c.name + '</tspan> (m/s)</text>');
      }
      frame.push('<text class="strip-label" x="' + (M.left - 6) + '" y="' + (M.top + M.strip / 2) + '" dy="0.32em" text-anchor="end">beats</text>');

      // x axis.
      const span = t1 - t0;
      const step = niceStep(span, Math.max(2, plotW / 90));
      const dec = decimalsFor(step);
      const yAxis = panelTop[1] + M.panel;
      const ticks = [];
      for (let t = Math.ceil(t0 / step - 1e-9) * step; t <= t1 + 1e-9; t += step) {
        const x = (M.left + xOf(t)).toFixed(1);
        ticks.push('<line class="tick" x1="' + x + '" x2="' + x + '" y1="' + yAxis + '" y2="' + (yAxis + 5) + '"/>');
        ticks.push('<text class="tick-label" x="' + x + '" y="' + (yAxis + 17) + '" text-anchor="middle">' + t.toFixed(dec) + '</text>');
        for (let p = 0; p < 2; p++) {
          ticks.push('<line class="grid grid-x" x1="' + x + '" x2="' + x + '" y1="' + panelTop[p] + '" y2="' + (panelTop[p] + M.panel) + '"/>');
        }
      }
      ticks.push('<text class="axis-title" x="' + (M.left + plotW) + '" y="' + (yAxis + 31) + '" text-anchor="end">time (s)</text>');
      frame.push(ticks.join(''));
      layers.frame.innerHTML = frame.join('');

      // Invalid frames.
      for (const [a, b] of invalidRuns) {
        if (b < t0 || a > t1) continue;
        const xa = Math.max(0, xOf(a));
        const xb = Math.min(plotW, xOf(b));
        for (let p = 0; p < 2; p++) {
          parts.push('<rect class="invalid" x="' + (M.left + xa).toFixed(1) + '" y="' + panelTop[p] + '" width="' + Math.max(1, xb - xa).toFixed(1) + '" height="' + M.panel + '"/>');
        }
      }

      // Beats: ticks in the strip; lines through the panels when they are far enough apart.
      const b0 = lowerBound(beats, t0);
      const b1 = lowerBound(beats, t1 + 1e-9);
      const spacing = b1 - b0 > 1 ? plotW / (b1 - b0) : plotW;
      let beatTicks = '';
      let beatLines = '';
      for (let i = b0; i < b1; i++) {
        const x = (M.left + xOf(beats[i])).toFixed(1);
        beatTicks += 'M' + x + ' ' + (M.top + 4) + 'V' + (M.top + M.strip - 2);
        if (spacing > 14) {
          for (let p = 0; p < 2; p++) beatLines += 'M' + x + ' ' + panelTop[p] + 'v' + M.panel;
        }
        drawn++;
      }
      if (beatLines) parts.push('<path class="beat-line" d="' + beatLines + '"/>');
      if (beatTicks) parts.push('<path class="beat" d="' + beatTicks + '"/>');

      // Curves and thresholds.
      for (let p = 0; p < 2; p++) {
        const c = curves[p];
        const path = curvePath(c, p);
        drawn += path.count;
        parts.push('<g clip-path="url(#kp-timeline-clip-' + p + ')" transform="translate(0 0)">');
        parts.push('<path class="curve ' + c.cls + '" d="' + path.d + '"/>');
        parts.push('</g>');
        if (isNum(c.threshold)) {
          const y = yOf(c, c.threshold, p).toFixed(1);
          parts.push('<line class="threshold ' + c.cls + '" x1="' + M.left + '" x2="' + (M.left + plotW) + '" y1="' + y + '" y2="' + y + '"/>');
          parts.push('<text class="threshold-label" x="' + (M.left + plotW - 4) + '" y="' + y + '" dy="-0.4em" text-anchor="end">threshold ' + fmt(c.threshold, 3) + ' m/s</text>');
          drawn++;
        }
        parts.push('<text class="panel-label" x="' + (M.left + 6) + '" y="' + (panelTop[p] + 14) + '">' + (p === 0 ? 'global energy' : 'local energy') + '</text>');
      }

      // Pause candidates on the curve(s) that found them.
      const c0 = lowerBound(candidates, t0, 'time_s');
      const c1 = lowerBound(candidates, t1 + 1e-9, 'time_s');
      const rc = 3;
      const dots = ['', ''];
      for (let i = c0; i < c1; i++) {
        const cand = candidates[i];
        const x = M.left + xOf(cand.time_s);
        const f = Math.round(cand.frame);
        for (let p = 0; p < 2; p++) {
          const src = cand.source;
          if (!(src === 'both' || (p === 0 && src === 'global') || (p === 1 && src === 'local'))) continue;
          const vals = curves[p].values;
          const v = vals && f >= 0 && f < n ? vals[f] : NaN;
          if (!Number.isFinite(v)) continue;
          const y = yOf(curves[p], v, p);
          dots[p] += 'M' + (x - rc).toFixed(1) + ' ' + y.toFixed(1) + 'a' + rc + ' ' + rc + ' 0 1 0 ' + 2 * rc + ' 0a' + rc + ' ' + rc + ' 0 1 0 ' + -2 * rc + ' 0';
          drawn++;
        }
      }
      for (let p = 0; p < 2; p++) if (dots[p]) parts.push('<path class="candidate" d="' + dots[p] + '"/>');

      // Keyposes: a line through both panels and a marker in the strip, one group each.
      const k0 = lowerBound(keyposes, t0, 'time_s');
      const k1 = lowerBound(keyposes, t1 + 1e-9, 'time_s');
      for (let i = k0; i < k1; i++) {
        const k = keyposes[i];
        const x = (M.left + xOf(k.time_s)).toFixed(1);
        const ym = M.top + M.strip / 2;
        parts.push('<g class="keypose" data-index="' + i + '" data-frame="' + k.frame + '" data-time-s="' + k.time_s + '">' +
          '<path class="hit" d="M' + x + ' ' + M.top + 'V' + (panelTop[1] + M.panel) + '"/>' +
          '<path class="keypose-line" d="M' + x + ' ' + panelTop[0] + 'v' + M.panel + 'M' + x + ' ' + panelTop[1] + 'v' + M.panel +
          'M' + (x - 5) + ' ' + (ym - 5) + 'h10l-5 9z"/></g>');
        drawn++;
      }
      layers.content.innerHTML = parts.join('');
      svg.setAttribute('data-drawn', String(drawn));
      readout.textContent = span < duration - 1e-9 ? 'Showing ' + fmt(t0, 2) + '–' + fmt(t1, 2) + ' s of ' + fmt(duration, 2) + ' s (double-click to reset)' : 'Showing all ' + fmt(duration, 2) + ' s';
      placeCursor();
      report.timings_ms.timeline_render = performance.now() - started;
      return drawn;
    }

    function placeCursor() {
      if (cursorTime === null || cursorTime < t0 || cursorTime > t1) {
        cursor.setAttribute('visibility', 'hidden');
        return;
      }
      const x = (M.left + xOf(cursorTime)).toFixed(1);
      cursor.setAttribute('x1', x);
      cursor.setAttribute('x2', x);
      cursor.setAttribute('visibility', 'visible');
    }

    let pending = false;
    function schedule() {
      if (pending) return;
      pending = true;
      requestAnimationFrame(() => {
        pending = false;
        render();
      });
    }

    function setView(a, b) {
      let span = Math.min(duration, Math.max(minSpan, b - a));
      a = Math.min(Math.max(0, a), duration - span);
      t0 = a;
      t1 = a + span;
      schedule();
    }

    const localX = (e) => e.clientX - svg.getBoundingClientRect().left - M.left;

    svg.addEventListener('wheel', (e) => {
      const x = localX(e);
      if (x < 0 || x > plotW) return;
      e.preventDefault();
      const delta = e.deltaY * (e.deltaMode === 1 ? 16 : e.deltaMode === 2 ? 400 : 1);
      const factor = Math.exp(delta * 0.0015);
      const tc = tOf(x);
      const span = Math.min(duration, Math.max(minSpan, (t1 - t0) * factor));
      setView(tc - (x / plotW) * span, tc - (x / plotW) * span + span);
      hideTooltip();
    }, { passive: false });

    let drag = null;
    svg.addEventListener('pointerdown', (e) => {
      if (e.button !== 0) return;
      drag = { x: e.clientX, t0, t1, moved: false };
      svg.setPointerCapture(e.pointerId);
    });
    svg.addEventListener('pointermove', (e) => {
      if (drag) {
        const dx = e.clientX - drag.x;
        if (Math.abs(dx) > 3) drag.moved = true;
        if (drag.moved) {
          const dt = (-dx / plotW) * (drag.t1 - drag.t0);
          setView(drag.t0 + dt, drag.t1 + dt);
          svg.classList.add('dragging');
          hideTooltip();
          return;
        }
      }
      hover(e);
    });
    const endDrag = (e) => {
      if (!drag) return;
      const click = !drag.moved;
      drag = null;
      svg.classList.remove('dragging');
      if (click && e.type === 'pointerup') {
        const x = localX(e);
        if (x >= 0 && x <= plotW && hooks.seek) hooks.seek(tOf(x));
      }
    };
    svg.addEventListener('pointerup', endDrag);
    svg.addEventListener('pointercancel', endDrag);
    svg.addEventListener('pointerleave', () => { if (!drag) hideTooltip(); });
    svg.addEventListener('dblclick', (e) => {
      e.preventDefault();
      setView(0, duration);
    });

    function hideTooltip() {
      tooltip.hidden = true;
      hoverLine.setAttribute('visibility', 'hidden');
    }

    function hover(e) {
      const x = localX(e);
      if (keyposes.length === 0 || x < -6 || x > plotW + 6) { hideTooltip(); return; }
      const t = tOf(x);
      let i = lowerBound(keyposes, t, 'time_s');
      let best = -1;
      let bestD = 7;  // pixels
      for (const j of [i - 1, i]) {
        if (j < 0 || j >= keyposes.length) continue;
        const dpx = Math.abs(xOf(keyposes[j].time_s) - x);
        if (dpx < bestD) { bestD = dpx; best = j; }
      }
      if (best < 0) { hideTooltip(); return; }
      const k = keyposes[best];
      tooltip.innerHTML = '<strong>Keypose ' + (best + 1) + ' of ' + keyposes.length + '</strong><br>' +
        'time ' + fmt(k.time_s, 3) + ' s · frame ' + k.frame + (isNum(k.beat_s) ? '<br>beat ' + fmt(k.beat_s, 3) + ' s' : '');
      tooltip.hidden = false;
      const kx = M.left + xOf(k.time_s);
      hoverLine.setAttribute('x1', kx.toFixed(1));
      hoverLine.setAttribute('x2', kx.toFixed(1));
      hoverLine.setAttribute('visibility', 'visible');
      const tw = tooltip.offsetWidth;
      const left = kx + 12 + tw > width ? kx - 12 - tw : kx + 12;
      tooltip.style.left = Math.max(0, left) + 'px';
      tooltip.style.top = (M.top + M.strip + 10) + 'px';
    }

    let lastWidth = 0;
    const onResize = () => {
      if (wrap.clientWidth !== lastWidth) {
        lastWidth = wrap.clientWidth;
        schedule();
      }
    };
    if (typeof ResizeObserver === 'function') new ResizeObserver(onResize).observe(wrap);
    else window.addEventListener('resize', onResize);

    lastWidth = wrap.clientWidth;
    render();
    return {
      setCursor(t) {
        cursorTime = t;
        placeCursor();
      },
    };
  }

  // ---------------------------------------------------------------------------------------------
  // Pose vocabulary (beyond the paper): a class gallery and the beats coloured by class.

  const CLASS_COLOURS = ['#2563eb', '#dc2626', '#16a34a', '#d97706', '#7c3aed', '#0891b2', '#db2777', '#65a30d',
    '#ea580c', '#4f46e5', '#0d9488', '#be123c', '#a16207', '#9333ea', '#0284c7', '#15803d'];
  function classColour(id) {
    return CLASS_COLOURS[id % CLASS_COLOURS.length];
  }

  function drawVocabulary(host, data) {
    const v = data.result && data.result.vocabulary;
    const g = data.gallery;
    const classes = (v && Array.isArray(v.classes)) ? v.classes : [];
    if (!classes.length) {
      note(host, 'No keyposes were found, so there is no pose vocabulary.', 'na');
      host.appendChild(el('div', { class: 'vocab-classes', 'data-drawn': '0' }));
      return null;
    }
    const K = g && Array.isArray(g.frames) ? g.frames.length : 0;
    const poses = K ? decode(g.poses) : [];
    const N = K ? Math.floor(poses.length / (K * 3)) : 0;
    const bones = ((data.skeleton && data.skeleton.bones) || []).filter((b) => b[0] < N && b[1] < N);
    let xmin = Infinity, xmax = -Infinity, ymin = Infinity, ymax = -Infinity;
    for (let i = 0; i < K * N; i++) {
      const x = poses[i * 3], y = poses[i * 3 + 1];
      if (!Number.isFinite(x) || !Number.isFinite(y)) continue;
      xmin = Math.min(xmin, x); xmax = Math.max(xmax, x); ymin = Math.min(ymin, y); ymax = Math.max(ymax, y);
    }
    if (!(xmax >= xmin)) { xmin = -1; xmax = 1; ymin = -1; ymax = 1; }
    const half = Math.max(xmax - xmin, 0.3) / 2;
    const xc = (xmin + xmax) / 2;
    const pad = 0.06 * Math.max(ymax - ymin, 2 * half);
    const vb = [xc - half - pad, -ymax - pad, 2 * (half + pad), ymax - ymin + 2 * pad];
    const figW = 96;
    const figH = Math.round(figW * vb[3] / vb[2]);
    const figurePath = (k) => {
      let d = '';
      const base = k * N * 3;
      const ok = (p) => Number.isFinite(poses[base + p * 3]) && Number.isFinite(poses[base + p * 3 + 1]);
      if (bones.length) {
        for (const [i, j] of bones) {
          if (!ok(i) || !ok(j)) continue;
          d += 'M' + poses[base + i * 3].toFixed(3) + ' ' + (-poses[base + i * 3 + 1]).toFixed(3) +
            'L' + poses[base + j * 3].toFixed(3) + ' ' + (-poses[base + j * 3 + 1]).toFixed(3);
        }
      } else {
        const r = 0.02 * Math.max(vb[2], vb[3]);
        for (let p = 0; p < N; p++) {
          if (!ok(p)) continue;
          d += 'M' + (poses[base + p * 3] - r).toFixed(3) + ' ' + (-poses[base + p * 3 + 1]).toFixed(3) + 'h' + (2 * r).toFixed(3);
        }
      }
      return d;
    };
    const pattern = v.pattern || {};
    host.appendChild(el('p', { class: 'facts', text: classes.length + ' pose class' + (classes.length === 1 ? '' : 'es') + ' over ' +
      (v.sequence || []).length + ' keyposes (chosen by ' + (v.chosen_by || '?') + ', silhouette ' + fmt(v.silhouette, 2) + ')' }));
    host.appendChild(el('p', { class: 'vocab-pattern', text: 'Pattern: ' + (pattern.text || 'none') }));
    // The beats coloured by class.
    const beats = String(v.beat_sequence || '');
    const seqIds = [];
    {
      const byBeat = new Map();
      (v.keypose_beats || []).forEach((b, k) => byBeat.set(b, (v.sequence || [])[k]));
      for (let b = 0; b < beats.length; b++) seqIds.push(byBeat.has(b) ? byBeat.get(b) : -1);
    }
    const W = Math.max(1, seqIds.length);
    let rects = '';
    seqIds.forEach((c, b) => {
      if (c < 0) return;
      const label = (classes[c] && classes[c].label) || String(c);
      rects += '<rect x="' + b + '" y="0" width="1" height="1" fill="' + classColour(c) + '"><title>beat ' + (b + 1) + ': ' + esc(label) + '</title></rect>';
    });
    const strip = el('div', { class: 'vocab-strip' });
    strip.innerHTML = '<svg class="vocab-timeline" viewBox="0 0 ' + W + ' 1" preserveAspectRatio="none" width="100%" height="22" role="img" aria-label="Beats coloured by pose class" data-drawn="' +
      seqIds.filter((c) => c >= 0).length + '"><rect x="0" y="0" width="' + W + '" height="1" fill="#f1f5f9"/>' + rects + '</svg>';
    host.appendChild(strip);
    if (beats.length <= 400 && classes.length <= 26) {
      // One cell per beat, in the strip's own columns, so that each letter sits under its beat.
      const letters = el('p', { class: 'vocab-letters' });
      letters.style.gridTemplateColumns = 'repeat(' + W + ', 1fr)';
      letters.style.fontSize = Math.max(6, Math.min(11, Math.floor(1100 / W))) + 'px';
      for (const ch of beats) letters.appendChild(el('span', { text: ch }));
      host.appendChild(letters);
    }
    // The class gallery.
    const html = [];
    for (const c of classes) {
      let faint = '';
      for (const m of c.members || []) {
        if (m !== c.medoid && m < K) faint += figurePath(m);
      }
      const bold = c.medoid < K ? figurePath(c.medoid) : '';
      const bars = (c.bar_positions || []).map((n, i) => (i + 1) + ':' + n).join(' ');
      html.push('<figure class="vocab-card" data-class="' + c.id + '" style="border-top-color:' + classColour(c.id) + '">' +
        '<svg class="figure" viewBox="' + vb.map((x) => x.toFixed(3)).join(' ') + '" width="' + figW + '" height="' + figH + '" data-drawn="' + (bold ? 1 : 0) +
        '" role="img" aria-label="Class ' + esc(c.label) + ': exemplar and ' + (c.members || []).length + ' members">' +
        (faint ? '<path class="vocab-members" d="' + faint + '" stroke="' + classColour(c.id) + '"/>' : '') +
        (bold ? '<path class="' + (bones.length ? 'bones' : 'points') + ' vocab-medoid" d="' + bold + '"/>' : '') + '</svg>' +
        '<figcaption><span class="vocab-label" style="color:' + classColour(c.id) + '">' + esc(c.label) + '</span> ×' + (c.members || []).length +
        '<br>spread ' + fmt(1000 * c.spread_m, 0) + ' mm<br><span class="vocab-bars" title="members per beat of the bar">bar ' + esc(bars) + '</span></figcaption></figure>');
    }
    const grid = el('div', { class: 'vocab-classes', 'data-drawn': String(classes.length) });
    grid.innerHTML = html.join('');
    host.appendChild(grid);
    return null;
  }

  // ---------------------------------------------------------------------------------------------
  // Fig. 1: the keypose gallery.

  function drawGallery(host, data, hooks) {
    const g = data.gallery;
    const K = g && Array.isArray(g.frames) ? g.frames.length : 0;
    if (!K) {
      note(host, 'No keyposes were found, so there is no gallery.', 'na');
      host.appendChild(el('div', { class: 'figures', 'data-drawn': '0' }));
      return null;
    }
    const poses = decode(g.poses);
    const N = Math.floor(poses.length / (K * 3));
    const bones = ((data.skeleton && data.skeleton.bones) || []).filter((b) => b[0] < N && b[1] < N);
    let xmin = Infinity, xmax = -Infinity, ymin = Infinity, ymax = -Infinity;
    for (let i = 0; i < K * N; i++) {
      const x = poses[i * 3];
      const y = poses[i * 3 + 1];
      if (!Number.isFinite(x) || !Number.isFinite(y)) continue;
      if (x < xmin) xmin = x;
      if (x > xmax) xmax = x;
      if (y < ymin) ymin = y;
      if (y > ymax) ymax = y;
    }
    if (!(xmax >= xmin)) {
      xmin = -1; xmax = 1; ymin = -1; ymax = 1;
    }
    // One viewBox for all: the same scale (metres), x right, y up (negated for SVG).
    const half = Math.max(xmax - xmin, 0.3) / 2;
    const xc = (xmin + xmax) / 2;
    const pad = 0.06 * Math.max(ymax - ymin, 2 * half);
    const vb = [xc - half - pad, -ymax - pad, 2 * (half + pad), ymax - ymin + 2 * pad];
    const aspect = vb[3] / vb[2];
    const figW = aspect > 2.2 ? 64 : 84;
    const figH = Math.round(figW * aspect);
    const r = Math.max(vb[2], vb[3]) * (bones.length ? 0.012 : 0.02);
    const times = g.times_s || [];
    const html = [];
    for (let k = 0; k < K; k++) {
      let d = '';
      let dots = '';
      let items = 0;
      const base = k * N * 3;
      const ok = (p) => Number.isFinite(poses[base + p * 3]) && Number.isFinite(poses[base + p * 3 + 1]);
      for (const [i, j] of bones) {
        if (!ok(i) || !ok(j)) continue;
        d += 'M' + poses[base + i * 3].toFixed(3) + ' ' + (-poses[base + i * 3 + 1]).toFixed(3) +
          'L' + poses[base + j * 3].toFixed(3) + ' ' + (-poses[base + j * 3 + 1]).toFixed(3);
        items++;
      }
      for (let p = 0; p < N; p++) {
        if (!ok(p)) continue;
        const x = poses[base + p * 3];
        const y = -poses[base + p * 3 + 1];
        dots += 'M' + (x - r).toFixed(3) + ' ' + y.toFixed(3) + 'a' + r.toFixed(4) + ' ' + r.toFixed(4) + ' 0 1 0 ' + (2 * r).toFixed(4) + ' 0a' + r.toFixed(4) + ' ' + r.toFixed(4) + ' 0 1 0 ' + (-2 * r).toFixed(4) + ' 0';
        if (!bones.length) items++;
      }
      const t = times[k];
      html.push('<figure class="keypose-card" data-index="' + k + '" tabindex="0" title="Show keypose ' + (k + 1) + ' in the player">' +
        '<svg class="figure" viewBox="' + vb.map((v) => v.toFixed(3)).join(' ') + '" width="' + figW + '" height="' + figH + '" data-drawn="' + items + '" role="img" aria-label="Keypose ' + (k + 1) + ' at ' + fmt(t, 2) + ' s">' +
        (d ? '<path class="bones" d="' + d + '"/>' : '') + '<path class="' + (bones.length ? 'joints' : 'points') + '" d="' + dots + '"/></svg>' +
        '<figcaption><span class="k-index">#' + (k + 1) + '</span> ' + fmt(t, 2) + ' s</figcaption></figure>');
    }
    const figures = el('div', { class: 'figures', 'data-drawn': String(K) });
    figures.innerHTML = html.join('');
    host.appendChild(el('p', { class: 'facts', text: K + ' keypose' + (K === 1 ? '' : 's') + (K > 40 ? ' (scroll to see all)' : '') }));
    host.appendChild(figures);
    const cards = figures.children;
    const pick = (e) => {
      const card = e.target.closest('.keypose-card');
      if (!card) return;
      const k = Number(card.getAttribute('data-index'));
      if (hooks.seek && isNum(times[k])) hooks.seek(times[k]);
    };
    figures.addEventListener('click', pick);
    figures.addEventListener('keydown', (e) => {
      if (e.key === 'Enter') pick(e);
    });
    let current = -1;
    return {
      setTime(t, rate) {
        // Highlight the keypose the player is on (within half a display frame).
        let best = -1;
        const tol = 0.5 / rate + 1e-6;
        let lo = 0, hi = K;
        while (lo < hi) {
          const mid = (lo + hi) >> 1;
          if (times[mid] < t) lo = mid + 1;
          else hi = mid;
        }
        for (const j of [lo - 1, lo]) if (j >= 0 && j < K && Math.abs(times[j] - t) <= tol) best = j;
        if (best === current) return;
        if (current >= 0 && cards[current]) cards[current].classList.remove('current');
        if (best >= 0 && cards[best]) cards[best].classList.add('current');
        current = best;
      },
    };
  }

  // ---------------------------------------------------------------------------------------------
  // Figs. 2–4: latent plots (orthographic 3-D, drag to rotate).

  const DEFAULT_YAW = -0.6;
  const DEFAULT_PITCH = 0.35;
  const BINS = 48;

  function LatentPlot(canvas, spec) {
    this.canvas = canvas;
    this.spec = spec;
    this.yaw = DEFAULT_YAW;
    this.pitch = DEFAULT_PITCH;
    this.ctx = canvas.getContext('2d');
    const s = spec;
    // Scale: the farthest drawn point from the origin of the latent space.
    let R = 0;
    const grow = (arr, rows, valid) => {
      if (!arr) return;
      for (let i = 0; i < rows; i++) {
        if (valid && !valid[i]) continue;
        const a = arr[i * 3], b = arr[i * 3 + 1], c = arr[i * 3 + 2];
        if (!Number.isFinite(a + b + c)) continue;
        const d = Math.hypot(a, b, c);
        if (d > R) R = d;
      }
    };
    grow(s.traj, s.rows, s.valid);
    grow(s.dots, s.dotCount, null);
    this.R = R > 0 ? R : 1;
    this.px = new Float32Array(Math.max(s.rows, s.dotCount));
    this.py = new Float32Array(Math.max(s.rows, s.dotCount));
    let drag = null;
    canvas.addEventListener('pointerdown', (e) => {
      if (e.button !== 0) return;
      drag = { x: e.clientX, y: e.clientY, yaw: this.yaw, pitch: this.pitch };
      canvas.setPointerCapture(e.pointerId);
      canvas.classList.add('dragging');
    });
    canvas.addEventListener('pointermove', (e) => {
      if (!drag) return;
      this.yaw = drag.yaw + (e.clientX - drag.x) * 0.01;
      this.pitch = Math.max(-Math.PI / 2, Math.min(Math.PI / 2, drag.pitch + (e.clientY - drag.y) * 0.01));
      this.schedule();
    });
    const end = () => {
      drag = null;
      canvas.classList.remove('dragging');
    };
    canvas.addEventListener('pointerup', end);
    canvas.addEventListener('pointercancel', end);
    canvas.addEventListener('dblclick', () => {
      this.yaw = DEFAULT_YAW;
      this.pitch = DEFAULT_PITCH;
      this.schedule();
    });
  }

  LatentPlot.prototype.schedule = function () {
    if (this.pending) return;
    this.pending = true;
    requestAnimationFrame(() => {
      this.pending = false;
      this.draw();
    });
  };

  LatentPlot.prototype.draw = function () {
    const canvas = this.canvas;
    const dpr = window.devicePixelRatio || 1;
    const W = Math.max(1, canvas.clientWidth);
    const H = Math.max(1, canvas.clientHeight);
    if (canvas.width !== Math.round(W * dpr) || canvas.height !== Math.round(H * dpr)) {
      canvas.width = Math.round(W * dpr);
      canvas.height = Math.round(H * dpr);
    }
    const ctx = this.ctx;
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.clearRect(0, 0, W, H);
    const s = this.spec;
    const cy = Math.cos(this.yaw), sy = Math.sin(this.yaw);
    const cp = Math.cos(this.pitch), sp = Math.sin(this.pitch);
    const scale = (0.42 * Math.min(W, H)) / this.R;
    const ox = W / 2, oy = H / 2;
    // z1 → x (right), z2 → depth, z3 → up; yaw about z3, then pitch (elevation).
    const px = this.px, py = this.py;
    const project = (arr, i, out) => {
      const a = arr[i * 3], b = arr[i * 3 + 1], c = arr[i * 3 + 2];
      const a1 = a * cy - b * sy;
      const b1 = a * sy + b * cy;
      out[0] = ox + scale * a1;
      out[1] = oy - scale * (c * cp + b1 * sp);
      out[2] = b1 * cp - c * sp;  // depth (larger: farther)
    };
    const tmp = [0, 0, 0];

    // Axes from the origin, with their names.
    const L = this.R * 1.05;
    const axes = [[L, 0, 0, 'z1'], [0, L, 0, 'z2'], [0, 0, L, 'z3']];
    ctx.lineWidth = 1;
    ctx.textAlign = 'center';
    ctx.textBaseline = 'middle';
    const labels = [];
    for (const [a, b, c, name] of axes) {
      const end = Float64Array.of(a, b, c);
      const neg = Float64Array.of(-a, -b, -c);
      project(neg, 0, tmp);
      const nx = tmp[0], ny = tmp[1];
      project(end, 0, tmp);
      ctx.strokeStyle = 'rgba(100, 116, 139, 0.35)';
      ctx.setLineDash([3, 3]);
      ctx.beginPath();
      ctx.moveTo(nx, ny);
      ctx.lineTo(ox, oy);
      ctx.stroke();
      ctx.setLineDash([]);
      ctx.strokeStyle = 'rgba(71, 85, 105, 0.8)';
      ctx.beginPath();
      ctx.moveTo(ox, oy);
      ctx.lineTo(tmp[0], tmp[1]);
      ctx.stroke();
      const dx = tmp[0] - ox, dy = tmp[1] - oy;
      const len = Math.hypot(dx, dy) || 1;
      labels.push([name, tmp[0] + (dx / len) * 11, tmp[1] + (dy / len) * 11]);
    }

    let drawn = 0;
    // Trajectory: one polyline coloured by time (BINS colour steps), broken at invalid rows.
    if (s.traj && s.rows > 1) {
      const rows = s.rows;
      ctx.lineWidth = 1.2;
      ctx.globalAlpha = s.dots ? 0.55 : 0.8;
      for (let b = 0; b < BINS; b++) {
        const i0 = Math.floor((b * (rows - 1)) / BINS);
        const i1 = Math.floor(((b + 1) * (rows - 1)) / BINS);
        if (i1 <= i0) continue;
        ctx.strokeStyle = s.colours[b];
        ctx.beginPath();
        let pen = false;
        for (let i = i0; i <= i1; i++) {
          const okRow = (!s.valid || s.valid[i]) && Number.isFinite(s.traj[i * 3] + s.traj[i * 3 + 1] + s.traj[i * 3 + 2]);
          if (!okRow) { pen = false; continue; }
          project(s.traj, i, tmp);
          if (pen) {
            ctx.lineTo(tmp[0], tmp[1]);
            drawn++;
          } else {
            ctx.moveTo(tmp[0], tmp[1]);
          }
          pen = true;
        }
        ctx.stroke();
      }
      ctx.globalAlpha = 1;
    }

    // Keyposes: dots, coloured by their time.
    if (s.dots && s.dotCount) {
      const count = s.dotCount;
      for (let i = 0; i < count; i++) {
        const d = s.dots;
        if (!Number.isFinite(d[i * 3] + d[i * 3 + 1] + d[i * 3 + 2])) { px[i] = NaN; continue; }
        project(d, i, tmp);
        px[i] = tmp[0];
        py[i] = tmp[1];
      }
      const r = count > 400 ? 2.5 : 3.5;
      ctx.strokeStyle = '#ffffff';
      ctx.lineWidth = 1;
      for (let i = 0; i < count; i++) {
        if (!Number.isFinite(px[i])) continue;
        ctx.fillStyle = s.dotColours[i];
        ctx.beginPath();
        ctx.arc(px[i], py[i], r, 0, 2 * Math.PI);
        ctx.fill();
        ctx.stroke();
        drawn++;
      }
    }
    // Axis names last, on a white halo, so that the data never hides them.
    ctx.font = '600 12px system-ui, sans-serif';
    ctx.lineWidth = 3;
    ctx.strokeStyle = 'rgba(255, 255, 255, 0.9)';
    ctx.fillStyle = '#334155';
    for (const [name, x, y] of labels) {
      ctx.strokeText(name, x, y);
      ctx.fillText(name, x, y);
    }
    canvas.setAttribute('data-drawn', String(drawn));
    this.drawn = drawn;
    return drawn;
  };

  function drawLatent(host, data) {
    const lat = data.latent || {};
    const tl = data.timeline || {};
    const rate = tl.rate_hz || (data.result && data.result.rate_hz) || 1;
    const step = lat.step > 0 ? lat.step : 1;
    const rows = lat.frames > 0 ? lat.frames : 0;
    const duration = Math.max(1e-9, ((tl.frames || rows * step) - 1) / rate);
    const dimOk = lat.dim >= 1;  // below 3, the missing coordinates are 0
    const valid = rows ? decode(lat.valid) : null;
    const kpTimes = ((tl.keyposes || []).map((k) => k.time_s));
    const kpFrames = ((tl.keyposes || []).map((k) => k.frame));
    const colours = [];
    for (let b = 0; b < BINS; b++) colours.push(rampColour((b + 0.5) / BINS));
    const timeColours = (times) => times.map((t) => rampColour(t / duration));

    const grid = el('div', { class: 'latent-grid' });
    host.appendChild(grid);
    const plots = [];
    const specs = [
      { id: 'latent-keyposes', tag: 'Fig. 2', title: 'Keyposes in the keypose basis' },
      { id: 'latent-keypose-basis', tag: 'Fig. 3', title: 'The motion in the keypose basis' },
      { id: 'latent-uniform-basis', tag: 'Fig. 4', title: 'The motion in the uniform basis' },
    ];
    const traj = {
      keypose: dimOk && rows ? decode(lat.keypose) : null,
      uniform: dimOk && rows ? decode(lat.uniform) : null,
    };
    const kpDots = dimOk ? decode(lat.keyposes) : null;
    // Keyposes in the uniform basis: the rows of the uniform trajectory at their frames.
    let uniformDots = null;
    if (traj.uniform && kpFrames.length) {
      uniformDots = new Float32Array(kpFrames.length * 3);
      for (let k = 0; k < kpFrames.length; k++) {
        const row = Math.round(kpFrames[k] / step);
        for (let c = 0; c < 3; c++) {
          uniformDots[k * 3 + c] = row >= 0 && row < rows && (!valid || valid[row]) ? traj.uniform[row * 3 + c] : NaN;
        }
      }
    }
    const inputs = [
      { traj: null, dots: kpDots, missing: 'keypose basis' },
      { traj: traj.keypose, dots: kpDots, missing: 'keypose basis' },
      { traj: traj.uniform, dots: uniformDots, missing: 'uniform basis' },
    ];
    for (let i = 0; i < 3; i++) {
      const spec = specs[i];
      const inp = inputs[i];
      const canvas = el('canvas', { id: spec.id, class: 'latent-canvas', 'data-drawn': '0', role: 'img', 'aria-label': spec.title + ' (z1, z2, z3)' });
      const fig = el('figure', { class: 'latent-figure' }, [
        el('figcaption', {}, [el('span', { class: 'fig-tag small', text: spec.tag }), spec.title]),
        el('div', { class: 'latent-box' }, [canvas]),
      ]);
      grid.appendChild(fig);
      if (dimOk && lat.dim < 3) {
        fig.appendChild(el('p', { class: 'note small-note', text: 'd = ' + lat.dim + ': ' + (lat.dim === 1 ? 'z2 and z3 are' : 'z3 is') + ' 0.' }));
      }
      const available = i === 0 ? !!(inp.dots && kpTimes.length) : !!inp.traj;
      if (!available) {
        const why = !dimOk ? 'Not available: no latent coordinates (d = ' + fmtValue(lat.dim) + ').' :
          i === 0 && kpDots && !kpTimes.length ? 'No keyposes.' : 'Not available: the analysis has no ' + inp.missing + '.';
        fig.querySelector('.latent-box').appendChild(el('p', { class: 'na-overlay note na', text: why }));
        canvas.setAttribute('data-drawn', '0');
        continue;
      }
      const dotCount = inp.dots ? Math.min(inp.dots.length / 3, kpTimes.length || inp.dots.length / 3) : 0;
      const plot = new LatentPlot(canvas, {
        traj: inp.traj, rows: inp.traj ? Math.min(rows, inp.traj.length / 3) : 0, valid,
        dots: inp.dots, dotCount,
        colours, dotColours: timeColours(kpTimes.slice(0, dotCount)),
      });
      plots.push(plot);
    }
    host.appendChild(el('div', { class: 'colour-bar' }, [
      el('span', { text: '0 s' }),
      el('span', { class: 'bar', style: 'background:' + RAMP_CSS }),
      el('span', { text: fmt(duration, 1) + ' s' }),
      el('span', { class: 'colour-bar-label', text: 'colour: time · dots: keyposes' }),
    ]));
    for (const p of plots) p.draw();
    if (typeof ResizeObserver === 'function') {
      let lastW = grid.clientWidth;
      new ResizeObserver(() => {
        if (grid.clientWidth === lastW) return;
        lastW = grid.clientWidth;
        for (const p of plots) p.schedule();
      }).observe(grid);
    }
  }

  // ---------------------------------------------------------------------------------------------
  // Table 1 and the run's facts.

  function table(headers, rows, cls) {
    const t = el('table', { class: cls || '' });
    if (headers) {
      const thead = el('thead');
      const tr = el('tr');
      for (const h of headers) tr.appendChild(el('th', { html: h, scope: 'col' }));
      thead.appendChild(tr);
      t.appendChild(thead);
    }
    const tbody = el('tbody');
    for (const row of rows) {
      const tr = el('tr');
      row.forEach((cell, i) => {
        const isHead = i === 0 && headers === null;
        const td = el(isHead ? 'th' : 'td', isHead ? { scope: 'row' } : {});
        if (cell && typeof cell === 'object' && 'html' in cell) td.innerHTML = cell.html;
        else td.textContent = cell;
        if (cell && typeof cell === 'object' && cell.cls) td.className = cell.cls;
        tr.appendChild(td);
      });
      tbody.appendChild(tr);
    }
    t.appendChild(tbody);
    return t;
  }

  function drawTables(host, data) {
    const r = data.result || {};
    const pca = r.pca || {};
    const d = r.dim;
    const bases = [['keypose', 'Keypose'], ['uniform', 'Uniform'], ['all_frames', 'All frames']];
    const headers = ['Basis', 'Frames'];
    for (let i = 1; i <= 5; i++) headers.push('ρ(' + i + ')');
    headers.push('Error total d′ (m)', 'Mean marker error (mm)', 'at keyposes (mm)');
    const rows = [];
    for (const [key, name] of bases) {
      const b = pca[key];
      if (!b) {
        rows.push([name, { html: '<span class="muted">not computed</span>' }, '', '', '', '', '', '', '', '']);
        continue;
      }
      const row = [name, fmtInt(b.frames)];
      for (let i = 0; i < 5; i++) {
        const v = Array.isArray(b.contribution) ? b.contribution[i] : null;
        row.push({ html: fmt(v, 3), cls: 'num' + (i + 1 === d ? ' at-d' : '') });
      }
      row.push({ html: fmt(b.error_total_m, 2), cls: 'num' });
      row.push({ html: fmt(isNum(b.mean_marker_error_m) ? b.mean_marker_error_m * 1000 : null, 1), cls: 'num' });
      row.push({ html: fmt(isNum(b.mean_marker_error_at_keyposes_m) ? b.mean_marker_error_at_keyposes_m * 1000 : null, 1), cls: 'num' });
      rows.push(row);
    }
    const t1 = table(headers, rows, 'table1');
    t1.id = 'table-1';
    t1.setAttribute('data-drawn', String(rows.length));
    const cap = el('caption', { text: 'Contribution ratios ρ(1..5) and reconstruction errors at d = ' + fmtValue(d) + ' (pose space: ' + fmtValue(r.pose_space) + '). The highlighted column is ρ(d).' });
    t1.insertBefore(cap, t1.firstChild);
    host.appendChild(el('div', { class: 'table-scroll' }, [t1]));

    // The run: tempo and counts.
    const sel = r.keypose_selection || {};
    const en = r.energy || {};
    const cands = r.candidates || [];
    const bySource = { global: 0, local: 0, both: 0 };
    for (const c of cands) if (c.source in bySource) bySource[c.source]++;
    const run = [
      ['Tempo', fmt(r.tempo_bpm, 2) + ' bpm'],
      ['Beat period', fmt(r.beat_period_s, 4) + ' s'],
      ['Beat confidence', fmt(r.beat_confidence, 3)],
      ['Beats in the motion', fmtValue(isNum(sel.beats_in_motion) ? sel.beats_in_motion : (r.beats_s || []).length)],
      ['Beats with a keypose', fmtValue(sel.beats_with_keypose)],
      ['Beats without a candidate', fmtValue(sel.beats_without_candidate)],
      ['Beats on invalid frames', fmtValue(sel.beats_on_invalid_frames)],
      ['Beats sharing a frame', fmtValue(sel.beats_sharing_a_frame)],
      ['Pause candidates', fmtValue(cands.length) + ' (global ' + bySource.global + ', local ' + bySource.local + ', both ' + bySource.both + ')'],
      ['Keyposes', fmtValue((r.keyposes || []).length)],
      ['Keypose window', '±' + fmt(sel.window_s, 3) + ' s'],
      ['Pose space', fmtValue(r.pose_space)],
      ['d', fmtValue(d)],
      ['Energy', fmtValue(en.form) + ', threshold ' + fmtValue(en.threshold_mode)],
      ['Threshold E_G', fmt(en.threshold_global_m_s, 4) + ' m/s'],
      ['Threshold E_L', fmt(en.threshold_local_m_s, 4) + ' m/s'],
      ['Energy minima', 'global ' + fmtValue(en.minima_global) + ', local ' + fmtValue(en.minima_local)],
      ['Version', fmtValue(r.keypose_version)],
    ];
    const blocks = el('div', { class: 'table-columns' });
    blocks.appendChild(el('div', { class: 'block' }, [el('h3', { text: 'Tempo and counts' }), table(null, run, 'kv')]));

    // Input files with their facts.
    const inputBlock = el('div', { class: 'block' }, [el('h3', { text: 'Input files' })]);
    const input = r.input || {};
    for (const [key, name] of [['motion', 'Motion'], ['audio', 'Song']]) {
      const facts = input[key];
      if (!facts) continue;
      const rowsIn = [];
      for (const k of Object.keys(facts)) {
        let v = facts[k];
        if (k === 'invalid_runs' && Array.isArray(v)) {
          v = v.length ? v.length + ' run' + (v.length === 1 ? '' : 's') + ': ' + v.slice(0, 6).map((x) => x.first_frame + '–' + x.last_frame + ' ' + x.reason).join(', ') + (v.length > 6 ? ', …' : '') : 'none';
        } else {
          v = fmtValue(v);
        }
        rowsIn.push([k, { html: esc(v), cls: k === 'names' ? 'long' : '' }]);
      }
      inputBlock.appendChild(el('h4', { text: name }));
      inputBlock.appendChild(table(null, rowsIn, 'kv code-keys'));
    }
    blocks.appendChild(inputBlock);
    host.appendChild(blocks);

    // Every option of the run.
    const opts = r.options || {};
    const optRows = Object.keys(opts).map((k) => [k, fmtValue(opts[k])]);
    const optBlock = el('div', { class: 'block block-wide' }, [el('h3', { text: 'Options' })]);
    const optTable = table(null, optRows, 'kv code-keys options');
    optTable.id = 'options-table';
    optBlock.appendChild(optTable);
    host.appendChild(optBlock);
    host.setAttribute('data-drawn', String(rows.length + run.length + optRows.length));
  }

  // ---------------------------------------------------------------------------------------------
  // Fig. 5: the player.

  function drawPlayer(host, data) {
    if (!data.player) {
      note(host, 'The player is not available: the analysis has no reconstructions to show.', 'na');
      return null;
    }
    const holder = el('div', { class: 'player-holder' });
    host.appendChild(holder);
    const player = window.KeyposePlayer.create(holder, data.player, { blind: false, seed: 1 });
    report.player = player;
    const p = data.player;
    if (p.note) host.appendChild(el('p', { class: 'note na', text: String(p.note) }));
    host.appendChild(el('p', { class: 'facts', text: 'Shown at ' + fmtValue(p.rate_hz) + ' Hz' +
      (p.step > 1 ? ' (one frame in ' + p.step + ' of ' + fmtValue(p.source_rate_hz) + ' Hz, interpolated between them)' : '') +
      (p.audio ? '; the song drives the clock while it plays.' : '; no song.') }));
    return player;
  }

  // ---------------------------------------------------------------------------------------------

  function readData() {
    const node = document.getElementById('keypose-data');
    if (!node) throw new Error('keypose report: no data block (#keypose-data)');
    const data = JSON.parse(node.textContent);
    if (!data || typeof data !== 'object') throw new Error('keypose report: the data block is not an object');
    if (data.schema && data.schema !== 'keypose-report/1') {
      console.warn('keypose report: unknown schema ' + data.schema + '; drawing what it can');
    }
    return data;
  }

  async function build() {
    const t00 = performance.now();
    const main = document.getElementById('report-main') || document.querySelector('main') || document.body;
    let data;
    try {
      data = readData();
    } catch (err) {
      main.appendChild(el('p', { class: 'note error', text: String(err.message || err) }));
      report.errors.push(err);
      console.error(err);
      resolveReady(report);
      return;
    }
    report.data = data;
    report.timings_ms.parse = performance.now() - t00;
    const title = data.title || (data.result && data.result.input && data.result.input.motion && data.result.input.motion.source) || 'keypose report';
    const h1 = document.getElementById('report-title');
    if (h1) h1.textContent = title;
    if (!document.title || document.title.indexOf('{{') >= 0) document.title = title + ' — keypose';
    const src = document.getElementById('report-source');
    const motion = data.result && data.result.input && data.result.input.motion;
    if (src && motion && motion.source && motion.source !== title) src.textContent = motion.source;
    const footer = document.getElementById('report-footer');
    if (footer && data.result && data.result.keypose_version) footer.textContent = 'Written by keypose ' + data.result.keypose_version + '.';

    const shells = buildShells(main);
    const hooks = {
      seek(t) {
        if (report.player) report.player.seek(t);
      },
    };
    let timeline = null;
    let gallery = null;
    const run = async (name, fn) => {
      const t0 = performance.now();
      try {
        const out = fn(shells[name], data, hooks);
        report.timings_ms[name] = performance.now() - t0;
        return out;
      } catch (err) {
        report.errors.push(err);
        shells[name].appendChild(el('p', { class: 'note error', text: 'This section could not be drawn: ' + (err.message || err) }));
        console.error(err);
        return null;
      } finally {
        await nextTask();
      }
    };
    await run('summary', drawSummary);
    timeline = await run('timeline', drawTimeline);
    await run('sync', drawSync);
    gallery = await run('gallery', drawGallery);
    await run('vocabulary', drawVocabulary);
    await run('latent', drawLatent);
    await run('tables', drawTables);
    const player = await run('player', drawPlayer);
    if (player) {
      const rate = data.player.rate_hz;
      player.on('frame', (s) => {
        if (timeline) timeline.setCursor(s.time_s);
        if (gallery) gallery.setTime(s.time_s, rate);
      });
      // Wait for the player's first drawn frame.
      await new Promise((resolve) => {
        const off = player.on('frame', () => {
          off();
          resolve();
        });
        setTimeout(resolve, 1000);
      });
    }
    report.timings_ms.total = performance.now() - t00;
    report.timings_ms.since_navigation = performance.now();
    document.documentElement.setAttribute('data-ready', 'true');
    resolveReady(report);
  }

  if (document.readyState === 'loading') document.addEventListener('DOMContentLoaded', () => build());
  else build();
})();
