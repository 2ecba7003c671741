// keypose player: the original dance between its reconstructions, with the music (the paper's
// Fig. 5). A component of its own: it reads only PlayerData (docs/report.md) and knows nothing of
// the report around it, so the perceptual study can reuse it. Plain ES2020, no dependencies.
(function () {
  'use strict';

  // ---------------------------------------------------------------------------------------------
  // Typed arrays from "b64:<type>:<base64>" strings (little-endian).

  const LITTLE_ENDIAN = new Uint8Array(new Uint16Array([1]).buffer)[0] === 1;
  const TYPES = {
    f32: { Array: Float32Array, size: 4, get: 'getFloat32' },
    f64: { Array: Float64Array, size: 8, get: 'getFloat64' },
    i16: { Array: Int16Array, size: 2, get: 'getInt16' },
    u8: { Array: Uint8Array, size: 1, get: 'getUint8' },
  };

  function base64Bytes(text) {
    if (typeof Uint8Array.fromBase64 === 'function') return Uint8Array.fromBase64(text);
    const bin = atob(text);
    const n = bin.length;
    const bytes = new Uint8Array(n);
    for (let i = 0; i < n; i++) bytes[i] = bin.charCodeAt(i);
    return bytes;
  }

  /** Decodes "b64:f32:…", "b64:i16:…" or "b64:u8:…" into a typed array; null stays null; typed
   *  arrays and plain number arrays pass through (plain arrays become Float64Array). */
  function decode(value) {
    if (value === null || value === undefined) return null;
    if (ArrayBuffer.isView(value)) return value;
    if (Array.isArray(value)) return Float64Array.from(value, (v) => (v === null ? NaN : v));
    if (typeof value !== 'string' || value.slice(0, 4) !== 'b64:') {
      throw new Error('keypose: expected a "b64:<type>:…" array, found ' + String(value).slice(0, 40));
    }
    const colon = value.indexOf(':', 4);
    const type = colon < 0 ? '' : value.slice(4, colon);
    const spec = TYPES[type];
    if (!spec) throw new Error('keypose: unknown array type "' + type + '" (expected f32, i16 or u8)');
    const bytes = base64Bytes(value.slice(colon + 1));
    if (bytes.length % spec.size !== 0) {
      throw new Error('keypose: ' + bytes.length + ' bytes is not a whole number of ' + type + ' values');
    }
    const count = bytes.length / spec.size;
    if (LITTLE_ENDIAN || spec.size === 1) {
      if (bytes.byteOffset % spec.size === 0) return new spec.Array(bytes.buffer, bytes.byteOffset, count);
      return new spec.Array(bytes.slice().buffer, 0, count);
    }
    const out = new spec.Array(count);
    const view = new DataView(bytes.buffer, bytes.byteOffset, bytes.length);
    for (let i = 0; i < count; i++) out[i] = view[spec.get](i * spec.size, true);
    return out;
  }

  // ---------------------------------------------------------------------------------------------
  // Small helpers.

  const MISSING = -32768;
  const SPEED_MIN = 0.25;
  const SPEED_MAX = 2;
  const TRACK_COLOURS = { keypose: '#2563eb', original: '#1f2937', uniform: '#ea580c' };
  const PALETTE = ['#2563eb', '#ea580c', '#059669', '#9333ea', '#db2777', '#0891b2'];
  const BLIND_COLOUR = '#475569';
  // Locked (the study's trials): every reconstruction in one colour, the original in another.
  const LOCKED_COLOUR = BLIND_COLOUR;
  const LOCKED_ORIGINAL_COLOUR = TRACK_COLOURS.original;
  const SVG_NS = 'http://www.w3.org/2000/svg';
  const GRID_STYLES = ['rgba(71, 85, 105, 0.30)', 'rgba(71, 85, 105, 0.17)', 'rgba(71, 85, 105, 0.07)'];
  const SHADOW = 'rgba(15, 23, 42, 0.10)';

  function mulberry32(seed) {
    let a = seed >>> 0;
    return function () {
      a = (a + 0x6d2b79f5) >>> 0;
      let t = a;
      t = Math.imul(t ^ (t >>> 15), t | 1);
      t ^= t + Math.imul(t ^ (t >>> 7), t | 61);
      return ((t ^ (t >>> 14)) >>> 0) / 4294967296;
    };
  }

  function clamp(x, lo, hi) {
    return x < lo ? lo : x > hi ? hi : x;
  }

  function el(tag, attrs, children) {
    const e = document.createElement(tag);
    if (attrs) {
      for (const k in attrs) {
        if (k === 'text') e.textContent = attrs[k];
        else if (attrs[k] !== false && attrs[k] !== null && attrs[k] !== undefined) e.setAttribute(k, attrs[k]);
      }
    }
    if (children) for (const c of children) e.appendChild(c);
    return e;
  }

  const ICONS = {
    play: 'M7 4.5v15l12-7.5z',
    pause: 'M6.5 4.5h4v15h-4zM13.5 4.5h4v15h-4z',
    stepBack: 'M6 5h2.5v14H6zM19 5v14L9.5 12z',
    stepForward: 'M15.5 5H18v14h-2.5zM5 5v14l9.5-7z',
    prevKey: 'M4 5h2.5v14H4zM13 5v14L6.5 12zM20.5 5v14L14 12z',
    nextKey: 'M17.5 5H20v14h-2.5zM11 5v14l6.5-7zM3.5 5v14l6.5-7z',
    swap: 'M7 7h11l-3-3M17 17H6l3 3',
    sound: 'M4 9.5h3.5L12 5.5v13l-4.5-4H4zM15 9a4 4 0 0 1 0 6M17.5 6.5a7.5 7.5 0 0 1 0 11',
    mute: 'M4 9.5h3.5L12 5.5v13l-4.5-4H4zM15.5 9.5l5 5M20.5 9.5l-5 5',
  };

  function icon(name) {
    const svg = document.createElementNS(SVG_NS, 'svg');
    svg.setAttribute('viewBox', '0 0 24 24');
    svg.setAttribute('aria-hidden', 'true');
    svg.setAttribute('class', 'kp-icon');
    const path = document.createElementNS(SVG_NS, 'path');
    path.setAttribute('d', ICONS[name]);
    if (name === 'swap' || name === 'sound' || name === 'mute') path.setAttribute('class', 'kp-icon-stroke');
    svg.appendChild(path);
    return svg;
  }

  function setIcon(button, name) {
    button.querySelector('path').setAttribute('d', ICONS[name]);
  }

  function quantile(values, q) {
    if (values.length === 0) return NaN;
    const s = Float64Array.from(values).sort();
    return s[Math.min(s.length - 1, Math.max(0, Math.round(q * (s.length - 1))))];
  }

  // Every player on the page; the keyboard drives the one used last.
  const players = [];
  let activePlayer = null;

  function onKeyDown(e) {
    const p = activePlayer;
    if (!p || e.defaultPrevented || e.ctrlKey || e.metaKey || e.altKey) return;
    const t = e.target;
    if (t && t !== document.body && t !== document.documentElement) {
      const inside = p.root.contains(t);
      const tag = t.tagName;
      const editable = t.isContentEditable || tag === 'TEXTAREA' || tag === 'SELECT' ||
        (tag === 'INPUT' && !/^(range|checkbox|button)$/i.test(t.type));
      if (editable) return;
      if (!inside && (tag === 'INPUT' || tag === 'BUTTON')) return;
    }
    const key = e.key;
    // Arrows on the speed slider change the speed, as on any slider.
    if (t && t.getAttribute && t.getAttribute('data-action') === 'speed' && key.slice(0, 5) === 'Arrow') return;
    if (key === ' ' || key === 'Spacebar') p.toggle();
    else if (key === 'ArrowLeft') p.step(-1);
    else if (key === 'ArrowRight') p.step(1);
    else if (!p.locked && (key === 'k' || key === 'K')) p.nextKeypose();
    else if (!p.locked && (key === 'j' || key === 'J')) p.previousKeypose();
    else return;
    e.preventDefault();
  }

  // ---------------------------------------------------------------------------------------------
  // The player.

  class Player {
    constructor(element, data, options) {
      if (!element || !element.appendChild) throw new Error('KeyposePlayer.create: no element to draw into');
      if (!data || typeof data !== 'object') throw new Error('KeyposePlayer.create: no PlayerData');
      options = options || {};
      const rate = Number(data.rate_hz);
      const frames = Math.floor(Number(data.frames));
      const points = Math.floor(Number(data.points));
      if (!(rate > 0) || !(frames >= 1) || !(points >= 1)) {
        throw new Error('KeyposePlayer: PlayerData needs rate_hz > 0, frames ≥ 1 and points ≥ 1');
      }
      if (!Array.isArray(data.tracks) || data.tracks.length === 0) {
        throw new Error('KeyposePlayer: PlayerData has no tracks');
      }
      // Locked: the study's trial page (docs/study.md). The views show the data's order with the
      // tracks' own labels, and nothing can change which figure a label names: no blind mode, no
      // swap, no hidden labels; no keypose times (they are the method's output: a cue); one
      // colour for every track but the original. Set by the option or by the data itself, so that
      // a page cannot forget it; it cannot be undone.
      this.locked = options.locked === true || data.locked === true;
      this.data = data;
      this.rate = rate;
      this.frames = frames;
      this.points = points;
      this.duration = (frames - 1) / rate;
      this.bones = (data.bones || []).filter(
        (b) => Array.isArray(b) && b[0] >= 0 && b[1] >= 0 && b[0] < points && b[1] < points);

      this.tracks = data.tracks.map((t, i) => {
        const origin = decode(t.origin);
        const offsets = decode(t.offsets_mm);
        if (!origin || origin.length < frames * 3) {
          throw new Error('KeyposePlayer: track "' + t.id + '": origin holds ' + (origin ? origin.length : 0) +
            ' values, expected ' + frames * 3);
        }
        if (!offsets || offsets.length < frames * points * 3) {
          throw new Error('KeyposePlayer: track "' + t.id + '": offsets_mm holds ' + (offsets ? offsets.length : 0) +
            ' values, expected ' + frames * points * 3);
        }
        const id = String(t.id === undefined ? 'track' + i : t.id);
        return { id, label: t.label || id, origin, offsets, colour: TRACK_COLOURS[id] || PALETTE[i % PALETTE.length] };
      });
      this.byId = new Map(this.tracks.map((t) => [t.id, t]));
      const order = Array.isArray(data.order) ? data.order.filter((id) => this.byId.has(String(id))).map(String) : [];
      this.defaultOrder = order.length ? order : this.tracks.map((t) => t.id);
      this.original = this.byId.get('original') ||
        this.byId.get(this.defaultOrder[Math.floor(this.defaultOrder.length / 2)]);
      this.keyposes = this.locked ? [] :
        (data.keyposes_s || []).filter((x) => Number.isFinite(x)).slice().sort((a, b) => a - b);

      this.rng = mulberry32(options.seed === undefined ? 1 : Number(options.seed) | 0);
      this.order = this.locked ? Object.freeze(this.defaultOrder.slice()) : this.defaultOrder.slice();
      this.blind = false;
      this.labels = this.locked || options.labels === undefined ? true : !!options.labels;
      this.draws = 0;
      this.speed = 1;
      this.time = 0;
      this.playing = false;
      this.listeners = { frame: [] };
      this.azimuth = 0;
      this.elevation = 0.2;
      this.dirty = true;
      this.lastNow = null;
      this.audioDriving = false;
      this.audioBlocked = false;
      this.audioTimeAtTick = null;
      this.lastFrame = -1;

      this.prepareCamera();
      this.buildDom(element);
      this.setupAudio(data.audio);
      if (options.speed !== undefined) this.setSpeed(options.speed);
      if (options.blind && !this.locked) this.setBlind(true);
      this.syncControls();

      players.push(this);
      if (!activePlayer) activePlayer = this;
      if (players.length === 1) document.addEventListener('keydown', onKeyDown);
      this.loop = this.loop.bind(this);
      this.raf = requestAnimationFrame(this.loop);
    }

    // ---- data-derived camera framing ------------------------------------------------------------

    prepareCamera() {
      const F = this.frames;
      const N = this.points;
      const o = this.original.origin;
      const off = this.original.offsets;
      // Root smoothed over about a second: a centred moving average of the origin (finite frames).
      const half = Math.max(1, Math.round(this.rate * 0.5));
      const sx = new Float64Array(F + 1);
      const sy = new Float64Array(F + 1);
      const sz = new Float64Array(F + 1);
      const sc = new Float64Array(F + 1);
      for (let f = 0; f < F; f++) {
        const x = o[f * 3];
        const y = o[f * 3 + 1];
        const z = o[f * 3 + 2];
        // A frame with no point seen has no root (its origin may be written as 0).
        let seen = false;
        for (let p = 0; p < N && !seen; p++) seen = off[(f * N + p) * 3] !== MISSING;
        const ok = seen && Number.isFinite(x) && Number.isFinite(y) && Number.isFinite(z);
        sx[f + 1] = sx[f] + (ok ? x : 0);
        sy[f + 1] = sy[f] + (ok ? y : 0);
        sz[f + 1] = sz[f] + (ok ? z : 0);
        sc[f + 1] = sc[f] + (ok ? 1 : 0);
      }
      const smooth = new Float32Array(F * 3);
      let px = 0;
      let py = 0;
      let pz = 0;
      for (let f = 0; f < F; f++) {
        const lo = Math.max(0, f - half);
        const hi = Math.min(F, f + half + 1);
        const c = sc[hi] - sc[lo];
        if (c > 0) {
          px = (sx[hi] - sx[lo]) / c;
          py = (sy[hi] - sy[lo]) / c;
          pz = (sz[hi] - sz[lo]) / c;
        }
        smooth[f * 3] = px;
        smooth[f * 3 + 1] = py;
        smooth[f * 3 + 2] = pz;
      }
      this.smoothRoot = smooth;

      // Floor, body height, reach and travel from up to 400 sampled frames of the original.
      const samples = Math.min(F, 400);
      const minY = [];
      const maxY = [];
      const reach = [];
      const travel = [];
      for (let s = 0; s < samples; s++) {
        const f = Math.floor((s * (F - 1)) / Math.max(1, samples - 1));
        const ox = o[f * 3];
        const oy = o[f * 3 + 1];
        const oz = o[f * 3 + 2];
        if (!Number.isFinite(ox + oy + oz)) continue;
        let lo = Infinity;
        let hi = -Infinity;
        let r = 0;
        for (let p = 0; p < N; p++) {
          const b = (f * N + p) * 3;
          if (off[b] === MISSING) continue;
          const y = oy + off[b + 1] / 1000;
          if (y < lo) lo = y;
          if (y > hi) hi = y;
          r = Math.max(r, Math.hypot(off[b] / 1000, off[b + 2] / 1000));
        }
        if (lo > hi) continue;
        minY.push(lo);
        maxY.push(hi);
        reach.push(r);
        travel.push(Math.hypot(ox - smooth[f * 3], oz - smooth[f * 3 + 2]));
      }
      if (minY.length) {
        this.floorY = quantile(minY, 0.1);
        this.height = Math.max(0.2, quantile(maxY, 0.9) - this.floorY);
        this.reach = Math.max(0.1, quantile(reach, 0.9));
        this.travel = quantile(travel, 0.95);
      } else {
        this.floorY = 0;
        this.height = 1.7;
        this.reach = 0.6;
        this.travel = 0;
      }
    }

    // ---- DOM ------------------------------------------------------------------------------------

    buildDom(element) {
      const root = el('div', { class: this.locked ? 'kp-player kp-locked' : 'kp-player', tabindex: '-1' });
      this.root = root;
      const views = el('div', { class: 'kp-views' });
      this.viewsEl = views;
      this.views = [];
      this.buildViews();
      root.appendChild(views);

      // Scrub bar with the keypose times beneath it (none when locked).
      const slider = el('input', {
        type: 'range', class: 'kp-slider', min: '0', max: String(this.frames - 1), step: '1', value: '0',
        'aria-label': 'Time', 'data-action': 'scrub',
      });
      this.slider = slider;
      const scrub = el('div', { class: 'kp-scrub' }, [slider]);
      if (!this.locked) {
        const ticks = document.createElementNS(SVG_NS, 'svg');
        ticks.setAttribute('class', 'kp-ticks');
        ticks.setAttribute('viewBox', '0 0 1000 10');
        ticks.setAttribute('preserveAspectRatio', 'none');
        ticks.setAttribute('aria-hidden', 'true');
        const tickPath = document.createElementNS(SVG_NS, 'path');
        let d = '';
        for (const k of this.keyposes) {
          const x = this.duration > 0 ? (k / this.duration) * 1000 : 0;
          if (x >= 0 && x <= 1000) d += 'M' + x.toFixed(2) + ' 0V10';
        }
        tickPath.setAttribute('d', d);
        ticks.appendChild(tickPath);
        scrub.appendChild(ticks);
      }
      root.appendChild(scrub);

      const button = (action, label, iconName, handler) => {
        const b = el('button', { type: 'button', class: 'kp-btn', 'data-action': action, 'aria-label': label, title: label });
        b.appendChild(icon(iconName));
        b.addEventListener('click', (e) => {
          e.preventDefault();
          handler();
        });
        return b;
      };
      this.playButton = button('play', 'Play (space)', 'play', () => this.toggle());
      this.playButton.classList.add('kp-primary');
      const stepBack = button('step-back', 'Step back one frame (←)', 'stepBack', () => this.step(-1));
      const stepForward = button('step-forward', 'Step forward one frame (→)', 'stepForward', () => this.step(1));
      const transport = el('div', { class: 'kp-group' }, this.locked ? [stepBack, this.playButton, stepForward] : [
        button('previous-keypose', 'Previous keypose (J)', 'prevKey', () => this.previousKeypose()),
        stepBack,
        this.playButton,
        stepForward,
        button('next-keypose', 'Next keypose (K)', 'nextKey', () => this.nextKeypose()),
      ]);
      this.timeText = el('span', { class: 'kp-time', 'aria-live': 'off' });

      this.speedInput = el('input', {
        type: 'range', min: String(SPEED_MIN), max: String(SPEED_MAX), step: '0.05', value: '1',
        'aria-label': 'Speed', 'data-action': 'speed',
      });
      this.speedText = el('output', { class: 'kp-speed-value', text: '1.00×' });
      this.speedInput.addEventListener('input', () => this.setSpeed(Number(this.speedInput.value)));
      const speed = el('label', { class: 'kp-speed' }, [el('span', { text: 'Speed' }), this.speedInput, this.speedText]);

      const options = el('div', { class: 'kp-group kp-options' }, [speed]);
      if (!this.locked) {
        const check = (action, text, handler) => {
          const input = el('input', { type: 'checkbox', 'data-action': action });
          input.addEventListener('change', () => handler(input.checked));
          const label = el('label', { class: 'kp-check' }, [input, el('span', { text })]);
          return { input, label };
        };
        const labels = check('labels', 'Labels', (on) => this.setLabels(on));
        const blind = check('blind', 'Blind', (on) => this.setBlind(on));
        this.labelsInput = labels.input;
        this.blindInput = blind.input;
        const swap = button('swap', 'Swap sides', 'swap', () => this.setOrder(this.order.slice().reverse()));
        swap.appendChild(el('span', { class: 'kp-btn-text', text: 'Swap' }));
        options.appendChild(labels.label);
        options.appendChild(swap);
        options.appendChild(blind.label);
      }
      this.optionsEl = options;

      const controls = el('div', { class: 'kp-controls' }, [transport, this.timeText, options]);
      root.appendChild(controls);
      element.appendChild(root);

      slider.addEventListener('input', () => this.seek(Number(slider.value) / this.rate));
      slider.addEventListener('pointerdown', () => { this.scrubbing = true; });
      const endScrub = () => { this.scrubbing = false; };
      slider.addEventListener('pointerup', endScrub);
      slider.addEventListener('pointercancel', endScrub);
      slider.addEventListener('change', endScrub);

      const activate = () => { activePlayer = this; };
      root.addEventListener('pointerdown', activate);
      root.addEventListener('focusin', activate);

      this.onResize = () => { this.dirty = true; this.resized = true; };
      if (typeof ResizeObserver === 'function') {
        this.resizeObserver = new ResizeObserver(this.onResize);
        this.resizeObserver.observe(views);
      } else {
        window.addEventListener('resize', this.onResize);
      }
      this.resized = true;
    }

    buildViews() {
      this.viewsEl.textContent = '';
      this.views = this.order.map(() => {
        const canvas = el('canvas', { class: 'kp-canvas', 'data-drawn': '0' });
        const label = el('div', { class: 'kp-label' });
        const view = el('div', { class: 'kp-view' }, [canvas, label]);
        this.viewsEl.appendChild(view);
        const v = {
          element: view, canvas, label, ctx: canvas.getContext('2d'), width: 0, height: 0,
          sx: new Float32Array(this.points), sy: new Float32Array(this.points),
          gx: new Float32Array(this.points), gy: new Float32Array(this.points),
          vis: new Uint8Array(this.points), gvis: new Uint8Array(this.points),
          drawn: -1, track: null, colour: null,
          // The pose last drawn (world metres, NaN where a point was not drawn) and where in the
          // motion: for views(), the test hook.
          pose: new Float64Array(this.points * 3).fill(NaN), poseAt: null,
        };
        this.attachDrag(canvas);
        return v;
      });
      this.resized = true;
      this.dirty = true;
    }

    attachDrag(canvas) {
      let dragging = null;
      canvas.addEventListener('pointerdown', (e) => {
        if (e.button !== 0) return;
        dragging = { x: e.clientX, azimuth: this.azimuth };
        canvas.setPointerCapture(e.pointerId);
        canvas.classList.add('kp-dragging');
      });
      canvas.addEventListener('pointermove', (e) => {
        if (!dragging) return;
        this.azimuth = dragging.azimuth - (e.clientX - dragging.x) * 0.01;
        this.dirty = true;
      });
      const end = () => {
        dragging = null;
        canvas.classList.remove('kp-dragging');
      };
      canvas.addEventListener('pointerup', end);
      canvas.addEventListener('pointercancel', end);
      canvas.addEventListener('dblclick', () => {
        this.azimuth = 0;
        this.dirty = true;
      });
    }

    // ---- audio ----------------------------------------------------------------------------------

    setupAudio(audio) {
      this.audio = null;
      this.offset = 0;
      if (!audio || !audio.src) return;
      const a = document.createElement('audio');
      a.preload = 'auto';
      a.className = 'kp-audio';
      a.hidden = true;
      this.offset = Number(audio.offset_s) || 0;
      if ('preservesPitch' in a) a.preservesPitch = true;
      else if ('webkitPreservesPitch' in a) a.webkitPreservesPitch = true;
      a.addEventListener('error', () => {
        this.audioBlocked = true;
        this.audioDriving = false;
        this.root.classList.add('kp-no-audio');
      });
      a.addEventListener('loadedmetadata', () => { this.dirty = true; });
      a.src = audio.src;
      this.root.appendChild(a);
      this.audio = a;

      const mute = el('button', { type: 'button', class: 'kp-btn', 'data-action': 'mute', 'aria-label': 'Mute', title: 'Mute' });
      mute.appendChild(icon('sound'));
      mute.addEventListener('click', () => {
        a.muted = !a.muted;
        setIcon(mute, a.muted ? 'mute' : 'sound');
        mute.setAttribute('aria-label', a.muted ? 'Unmute' : 'Mute');
        mute.title = mute.getAttribute('aria-label');
      });
      this.optionsEl.appendChild(mute);
    }

    /** True when the song has sound at motion time t. */
    songCovers(t) {
      const a = this.audio;
      if (!a || this.audioBlocked) return false;
      const d = a.duration;
      const s = t + this.offset;
      return Number.isFinite(d) && s >= 0 && s < d - 0.02;
    }

    startAudio(t) {
      const a = this.audio;
      a.playbackRate = this.speed;
      try {
        a.currentTime = t + this.offset;
      } catch (err) {
        return;
      }
      this.audioDriving = true;
      this.audioTimeAtTick = null;
      const promise = a.play();
      if (promise && promise.catch) {
        promise.catch(() => {
          // Refused (autoplay policy, no decoder) or interrupted by pause(): the wall clock goes on.
          if (this.playing && a.paused) {
            this.audioDriving = false;
            this.audioBlocked = true;
          }
        });
      }
    }

    stopAudio() {
      this.audioDriving = false;
      if (this.audio && !this.audio.paused) this.audio.pause();
    }

    // ---- the API --------------------------------------------------------------------------------

    play() {
      if (this.playing) return;
      if (this.time >= this.duration - 1e-9) this.time = 0;
      this.playing = true;
      this.lastNow = null;
      this.audioBlocked = this.audio ? this.audio.error !== null : false;
      if (this.songCovers(this.time)) this.startAudio(this.time);
      this.dirty = true;
      this.syncControls();
    }

    pause() {
      if (!this.playing) return;
      this.playing = false;
      this.stopAudio();
      this.dirty = true;
      this.syncControls();
    }

    toggle() {
      if (this.playing) this.pause();
      else this.play();
    }

    seek(t) {
      t = Number(t);
      if (!Number.isFinite(t)) return;
      this.time = clamp(t, 0, this.duration);
      this.lastNow = null;
      this.audioTimeAtTick = null;
      if (this.audio) {
        if (this.songCovers(this.time)) {
          if (this.playing) {
            if (this.audio.paused) this.startAudio(this.time);
            else this.audio.currentTime = this.time + this.offset;
          } else {
            this.audio.currentTime = this.time + this.offset;
          }
        } else if (this.playing) {
          this.stopAudio();
        }
      }
      this.dirty = true;
    }

    step(direction) {
      this.pause();
      const d = direction < 0 ? -1 : 1;
      const f = clamp(this.frameAt(this.time) + d, 0, this.frames - 1);
      this.seek(f / this.rate);
    }

    nextKeypose() {
      const eps = 0.5 / this.rate;
      for (const k of this.keyposes) {
        if (k > this.time + eps) {
          this.seek(k);
          return;
        }
      }
    }

    previousKeypose() {
      const eps = 0.5 / this.rate;
      for (let i = this.keyposes.length - 1; i >= 0; i--) {
        if (this.keyposes[i] < this.time - eps) {
          this.seek(this.keyposes[i]);
          return;
        }
      }
    }

    setSpeed(x) {
      x = Number(x);
      if (!Number.isFinite(x)) return;
      this.speed = clamp(x, SPEED_MIN, SPEED_MAX);
      if (this.audio) this.audio.playbackRate = this.speed;
      this.syncControls();
    }

    setOrder(order) {
      if (this.locked || !Array.isArray(order)) return;
      const ids = order.map(String).filter((id) => this.byId.has(id));
      if (ids.length === 0) return;
      this.order = ids;
      if (this.views.length !== ids.length) this.buildViews();
      this.dirty = true;
      this.syncControls();
    }

    setLabels(on) {
      if (this.locked) return;
      this.labels = !!on;
      this.dirty = true;
      this.syncControls();
    }

    setBlind(on) {
      if (this.locked) return;
      on = !!on;
      if (on) {
        // The original in the middle, the others shuffled around it (seeded).
        const others = this.defaultOrder.filter((id) => id !== this.original.id);
        for (let i = others.length - 1; i > 0; i--) {
          const j = Math.floor(this.rng() * (i + 1));
          const tmp = others[i];
          others[i] = others[j];
          others[j] = tmp;
        }
        const mid = Math.floor(others.length / 2 + (others.length % 2 ? this.rng() : 0.5));
        const order = others.slice(0, mid).concat([this.original.id], others.slice(mid));
        this.blind = true;
        this.setOrder(order);
      } else {
        this.blind = false;
        this.setOrder(this.defaultOrder.slice());
      }
      this.dirty = true;
      this.syncControls();
    }

    state() {
      return {
        time_s: this.time,
        frame: this.frameAt(this.time),
        playing: this.playing,
        speed: this.speed,
        order: this.order.slice(),
        blind: this.blind,
        labels: this.labels,
        locked: this.locked,
        // While the song drives the clock, the song time this frame was drawn at (so that
        // time_s = audio_time_s − offset_s exactly); else the song's current time.
        audio_time_s: !this.audio ? null :
          this.playing && this.audioDriving && this.audioTimeAtTick !== null && this.time < this.duration
            ? this.audioTimeAtTick : this.audio.currentTime,
      };
    }

    /** What each view shows, left to right, as drawn (shown()): `label` (its text, null when hidden),
     *  `track` (the id of the track draw() uses for it), `colour`, and the pose it last drew:
     *  `pose` (x, y, z per point in world metres, NaN where not drawn; null before the first
     *  draw) at `pose_at` ({time_s, frame0, frame1, weight}: frame0 · (1 − weight) + frame1 ·
     *  weight), `draws` (frames drawn so far). The study page builds its vote's `shown` from it;
     *  tests identify each drawn figure by comparing its pose with the tracks. */
    shown() {
      return this.views.map((v) => ({
        label: v.label.hidden || !v.track ? null : v.label.textContent,
        track: v.track ? v.track.id : null,
        colour: v.colour,
        pose: v.poseAt ? Array.from(v.pose) : null,
        pose_at: v.poseAt ? Object.assign({}, v.poseAt) : null,
        draws: this.draws,
      }));
    }

    /** Subscribes to an event ("frame": after each drawn frame, with state()). Returns a
     *  function that unsubscribes. */
    on(name, fn) {
      if (!this.listeners[name]) this.listeners[name] = [];
      this.listeners[name].push(fn);
      return () => {
        const list = this.listeners[name];
        const i = list.indexOf(fn);
        if (i >= 0) list.splice(i, 1);
      };
    }

    /** Stops drawing, silences the song and removes the player from the page. */
    destroy() {
      cancelAnimationFrame(this.raf);
      this.destroyed = true;
      this.stopAudio();
      if (this.resizeObserver) this.resizeObserver.disconnect();
      else window.removeEventListener('resize', this.onResize);
      const i = players.indexOf(this);
      if (i >= 0) players.splice(i, 1);
      if (activePlayer === this) activePlayer = players[0] || null;
      if (players.length === 0) document.removeEventListener('keydown', onKeyDown);
      if (this.root.parentNode) this.root.parentNode.removeChild(this.root);
    }

    frameAt(t) {
      return clamp(Math.floor(t * this.rate + 1e-6), 0, this.frames - 1);
    }

    emit(name, value) {
      const list = this.listeners[name];
      if (!list || list.length === 0) return;
      for (const fn of list.slice()) {
        try {
          fn(value);
        } catch (err) {
          setTimeout(() => { throw err; });
        }
      }
    }

    syncControls() {
      if (!this.playButton) return;
      setIcon(this.playButton, this.playing ? 'pause' : 'play');
      const label = this.playing ? 'Pause (space)' : 'Play (space)';
      this.playButton.setAttribute('aria-label', label);
      this.playButton.title = label;
      this.playButton.setAttribute('aria-pressed', this.playing ? 'true' : 'false');
      if (Number(this.speedInput.value) !== this.speed) this.speedInput.value = String(this.speed);
      this.speedText.textContent = this.speed.toFixed(2) + '×';
      if (this.labelsInput) this.labelsInput.checked = this.labels;
      if (this.blindInput) this.blindInput.checked = this.blind;
      this.root.classList.toggle('kp-blind', this.blind);
      this.root.classList.toggle('kp-playing', this.playing);
      this.updateLabels();
      this.dirty = true;
    }

    // ---- the clock and drawing ------------------------------------------------------------------

    loop(now) {
      if (this.destroyed) return;
      this.raf = requestAnimationFrame(this.loop);
      this.tick(now);
    }

    tick(now) {
      const before = this.time;
      if (this.playing) {
        const a = this.audio;
        let t;
        if (this.audioDriving && a && !a.paused && !a.ended) {
          this.audioTimeAtTick = a.currentTime;
          t = this.audioTimeAtTick - this.offset;
        } else {
          this.audioDriving = false;
          const dt = this.lastNow === null ? 0 : Math.min(0.25, (now - this.lastNow) / 1000);
          t = this.time + dt * this.speed;
          // Entering the song's span (or its metadata arrived): hand the clock to the song.
          if (a && a.paused && this.songCovers(t)) this.startAudio(t);
        }
        if (t >= this.duration) {
          this.time = this.duration;
          this.pause();
        } else {
          this.time = Math.max(0, t);
        }
      }
      this.lastNow = now;
      if (this.time !== before) this.dirty = true;
      if (!this.dirty) return;
      this.dirty = false;
      this.draw();
      const frame = this.frameAt(this.time);
      if (!this.scrubbing && Number(this.slider.value) !== frame) this.slider.value = String(frame);
      const text = this.time.toFixed(2) + ' s / ' + this.duration.toFixed(2) + ' s · frame ' + frame;
      if (text !== this.timeText.textContent) this.timeText.textContent = text;
      this.lastFrame = frame;
      if (this.listeners.frame.length) this.emit('frame', this.state());
    }

    resize() {
      const dpr = window.devicePixelRatio || 1;
      for (const v of this.views) {
        const w = Math.max(1, v.canvas.clientWidth);
        const h = Math.max(1, v.canvas.clientHeight);
        if (v.width !== w || v.height !== h || v.dpr !== dpr) {
          v.width = w;
          v.height = h;
          v.dpr = dpr;
          v.canvas.width = Math.round(w * dpr);
          v.canvas.height = Math.round(h * dpr);
        }
      }
      this.resized = false;
    }

    /** Which track each view shows, and its label: the track's own (always when locked), or in
     *  blind mode "Original" for the original and "A", "B", … left to right for the others. */
    updateLabels() {
      let blindIndex = 0;
      for (let i = 0; i < this.views.length; i++) {
        const v = this.views[i];
        const track = this.byId.get(this.order[i]);
        v.track = track;
        const text = this.blind ? (track === this.original ? 'Original' : String.fromCharCode(65 + blindIndex++)) : track.label;
        if (v.label.textContent !== text) v.label.textContent = text;
        if (v.label.hidden !== !this.labels) v.label.hidden = !this.labels;
        const tag = this.blind ? 'hidden' : track.id;  // never blind when locked
        if (v.element.getAttribute('data-track') !== tag) v.element.setAttribute('data-track', tag);
      }
    }

    draw() {
      if (this.resized) this.resize();
      if (this.views.length && !this.views[0].track) this.updateLabels();
      const F = this.frames;
      const u = clamp(this.time * this.rate, 0, F - 1);
      let f0 = Math.floor(u);
      let a = u - f0;
      if (f0 >= F - 1) {
        f0 = F - 1;
        a = 0;
      }
      const f1 = Math.min(F - 1, f0 + 1);
      const sr = this.smoothRoot;
      const target = this.cameraTarget || (this.cameraTarget = new Float64Array(3));
      target[0] = sr[f0 * 3] * (1 - a) + sr[f1 * 3] * a;
      target[1] = this.floorY + this.height * 0.5;
      target[2] = sr[f0 * 3 + 2] * (1 - a) + sr[f1 * 3 + 2] * a;
      for (let i = 0; i < this.views.length; i++) {
        const v = this.views[i];
        const track = v.track;
        const colour = this.locked ? (track === this.original ? LOCKED_ORIGINAL_COLOUR : LOCKED_COLOUR)
          : this.blind && track !== this.original ? BLIND_COLOUR : track.colour;
        v.colour = colour;
        const drawn = this.drawView(v, track, f0, f1, a, target, colour);
        v.poseAt = { time_s: this.time, frame0: f0, frame1: f1, weight: a };
        if (drawn !== v.drawn) {
          v.drawn = drawn;
          v.canvas.setAttribute('data-drawn', String(drawn));
        }
      }
      this.draws++;
    }

    /** Sets the camera for a view of size W × H: it orbits the vertical through the target,
     *  looking slightly down, far enough that the dancer and a second of travel fit. */
    setCamera(W, H, target) {
      const c = this.camera || (this.camera = { grid: [new Float32Array(2304), new Float32Array(2304), new Float32Array(2304)], gridCount: [0, 0, 0] });
      const tanHalf = Math.tan((30 * Math.PI) / 360);
      const halfH = this.height * 0.62 + this.travel * 0.3;
      const halfW = Math.max(this.reach, this.height * 0.3) * 1.25 + this.travel;
      const dist = Math.max(halfH / tanHalf, halfW / (tanHalf * (W / H))) + this.reach;
      const st = Math.sin(this.azimuth);
      const ct = Math.cos(this.azimuth);
      const sp = Math.sin(this.elevation);
      const cp = Math.cos(this.elevation);
      c.dist = dist;
      c.x = target[0] + dist * st * cp;
      c.y = target[1] + dist * sp;
      c.z = target[2] + dist * ct * cp;
      c.fx = -st * cp; c.fy = -sp; c.fz = -ct * cp;   // forward
      c.rx = ct; c.rz = -st;                          // right (horizontal)
      c.ux = -st * sp; c.uy = cp; c.uz = -ct * sp;    // up
      c.focal = H / 2 / tanHalf;
      c.hw = W / 2;
      c.hh = H / 2;
      c.near = 0.05;
      return c;
    }

    /** Camera coordinates of a world point into c.ox, c.oy, c.oz (depth). */
    toCamera(c, x, y, z) {
      const dx = x - c.x;
      const dy = y - c.y;
      const dz = z - c.z;
      c.ox = dx * c.rx + dz * c.rz;
      c.oy = dx * c.ux + dy * c.uy + dz * c.uz;
      c.oz = dx * c.fx + dy * c.fy + dz * c.fz;
    }

    /** Floor grid: 0.5 m squares fixed in the world, in three levels fading with the distance
     *  from the dancer; segments clipped at the near plane, written into c.grid. */
    buildGrid(c, target) {
      const spacing = 0.5;
      const lines = 8;
      const gx0 = Math.round(target[0] / spacing) * spacing;
      const gz0 = Math.round(target[2] / spacing) * spacing;
      c.gridCount[0] = c.gridCount[1] = c.gridCount[2] = 0;
      for (let i = -lines; i <= lines; i++) {
        for (let j = -lines; j < lines; j++) {
          this.gridSegment(c, target, gx0 + i * spacing, gz0 + j * spacing, gx0 + i * spacing, gz0 + (j + 1) * spacing);
          this.gridSegment(c, target, gx0 + j * spacing, gz0 + i * spacing, gx0 + (j + 1) * spacing, gz0 + i * spacing);
        }
      }
    }

    gridSegment(c, target, x0, z0, x1, z1) {
      const y = this.floorY;
      this.toCamera(c, x0, y, z0);
      let ax = c.ox, ay = c.oy, az = c.oz;
      this.toCamera(c, x1, y, z1);
      let bx = c.ox, by = c.oy, bz = c.oz;
      const near = c.near;
      if (az < near && bz < near) return;
      if (az < near) {
        const k = (near - az) / (bz - az);
        ax += (bx - ax) * k; ay += (by - ay) * k; az = near;
      } else if (bz < near) {
        const k = (near - bz) / (az - bz);
        bx += (ax - bx) * k; by += (ay - by) * k; bz = near;
      }
      const r = Math.hypot((x0 + x1) / 2 - target[0], (z0 + z1) / 2 - target[2]);
      const level = r < 1.6 ? 0 : r < 2.8 ? 1 : 2;
      const buf = c.grid[level];
      let n = c.gridCount[level];
      if (n + 4 > buf.length) return;
      buf[n++] = c.hw + (c.focal * ax) / az;
      buf[n++] = c.hh - (c.focal * ay) / az;
      buf[n++] = c.hw + (c.focal * bx) / bz;
      buf[n++] = c.hh - (c.focal * by) / bz;
      c.gridCount[level] = n;
    }

    drawView(v, track, f0, f1, a, target, colour) {
      const ctx = v.ctx;
      const W = v.width;
      const H = v.height;
      ctx.setTransform(v.dpr, 0, 0, v.dpr, 0, 0);
      ctx.clearRect(0, 0, W, H);
      const c = this.setCamera(W, H, target);
      this.buildGrid(c, target);
      ctx.lineWidth = 1;
      for (let l = 0; l < 3; l++) {
        const p = c.grid[l];
        const n = c.gridCount[l];
        if (n === 0) continue;
        ctx.strokeStyle = GRID_STYLES[l];
        ctx.beginPath();
        for (let i = 0; i < n; i += 4) {
          ctx.moveTo(p[i], p[i + 1]);
          ctx.lineTo(p[i + 2], p[i + 3]);
        }
        ctx.stroke();
      }

      // The figure at the interpolated time (linear between display frames), and its shadow.
      const N = this.points;
      const o = track.origin;
      const off = track.offsets;
      const o0x = o[f0 * 3], o0y = o[f0 * 3 + 1], o0z = o[f0 * 3 + 2];
      const o1x = o[f1 * 3], o1y = o[f1 * 3 + 1], o1z = o[f1 * 3 + 2];
      const ok0 = Number.isFinite(o0x + o0y + o0z);
      const ok1 = Number.isFinite(o1x + o1y + o1z);
      const sx = v.sx, sy = v.sy, vis = v.vis, gx = v.gx, gy = v.gy, gvis = v.gvis, pose = v.pose;
      const floorY = this.floorY;
      const focal = c.focal, hw = c.hw, hh = c.hh, near = c.near;
      let visible = 0;
      let depth = 0;
      for (let p = 0; p < N; p++) {
        const b0 = (f0 * N + p) * 3;
        const b1 = (f1 * N + p) * 3;
        const m0 = !ok0 || off[b0] === MISSING;
        const m1 = !ok1 || off[b1] === MISSING;
        let x, y, z;
        if (!m0 && !m1) {
          x = (o0x + off[b0] / 1000) * (1 - a) + (o1x + off[b1] / 1000) * a;
          y = (o0y + off[b0 + 1] / 1000) * (1 - a) + (o1y + off[b1 + 1] / 1000) * a;
          z = (o0z + off[b0 + 2] / 1000) * (1 - a) + (o1z + off[b1 + 2] / 1000) * a;
        } else if (!m0 && a < 0.5) {
          x = o0x + off[b0] / 1000; y = o0y + off[b0 + 1] / 1000; z = o0z + off[b0 + 2] / 1000;
        } else if (!m1 && a >= 0.5) {
          x = o1x + off[b1] / 1000; y = o1y + off[b1 + 1] / 1000; z = o1z + off[b1 + 2] / 1000;
        } else {
          vis[p] = 0;
          gvis[p] = 0;
          pose[p * 3] = pose[p * 3 + 1] = pose[p * 3 + 2] = NaN;
          continue;
        }
        this.toCamera(c, x, y, z);
        if (c.oz > near) {
          vis[p] = 1;
          sx[p] = hw + (focal * c.ox) / c.oz;
          sy[p] = hh - (focal * c.oy) / c.oz;
          visible++;
          depth += c.oz;
          pose[p * 3] = x;
          pose[p * 3 + 1] = y;
          pose[p * 3 + 2] = z;
        } else {
          vis[p] = 0;
          pose[p * 3] = pose[p * 3 + 1] = pose[p * 3 + 2] = NaN;
        }
        this.toCamera(c, x, floorY, z);
        if (c.oz > near) {
          gvis[p] = 1;
          gx[p] = hw + (focal * c.ox) / c.oz;
          gy[p] = hh - (focal * c.oy) / c.oz;
        } else {
          gvis[p] = 0;
        }
      }
      const scale = visible ? focal / (depth / visible) : focal / c.dist;  // pixels per metre
      const bones = this.bones;
      let drawn = 0;
      ctx.lineCap = 'round';
      ctx.lineJoin = 'round';
      if (bones.length) {
        ctx.strokeStyle = SHADOW;
        ctx.lineWidth = clamp(scale * 0.05, 2, 9);
        ctx.beginPath();
        for (let i = 0; i < bones.length; i++) {
          const p = bones[i][0];
          const q = bones[i][1];
          if (!gvis[p] || !gvis[q]) continue;
          ctx.moveTo(gx[p], gy[p]);
          ctx.lineTo(gx[q], gy[q]);
        }
        ctx.stroke();
        ctx.strokeStyle = colour;
        ctx.lineWidth = clamp(scale * 0.03, 1.5, 6);
        ctx.beginPath();
        for (let i = 0; i < bones.length; i++) {
          const p = bones[i][0];
          const q = bones[i][1];
          if (!vis[p] || !vis[q]) continue;
          ctx.moveTo(sx[p], sy[p]);
          ctx.lineTo(sx[q], sy[q]);
          drawn++;
        }
        ctx.stroke();
      } else {
        ctx.fillStyle = SHADOW;
        ctx.beginPath();
        const rs = clamp(scale * 0.02, 1.5, 5);
        for (let p = 0; p < N; p++) {
          if (!gvis[p]) continue;
          ctx.moveTo(gx[p] + rs, gy[p]);
          ctx.arc(gx[p], gy[p], rs, 0, 2 * Math.PI);
        }
        ctx.fill();
      }
      // Points: small joints on a skeleton, larger dots without one.
      const r = bones.length ? clamp(scale * 0.018, 1.2, 4) : clamp(scale * 0.025, 2, 6);
      ctx.fillStyle = colour;
      ctx.beginPath();
      for (let p = 0; p < N; p++) {
        if (!vis[p]) continue;
        ctx.moveTo(sx[p] + r, sy[p]);
        ctx.arc(sx[p], sy[p], r, 0, 2 * Math.PI);
        drawn++;
      }
      ctx.fill();
      return drawn;
    }
  }

  window.KeyposePlayer = {
    version: 1,
    /** Creates a player inside `element` from PlayerData (docs/report.md). Options: blind
     *  (false), seed (1: the blind mode's random sides), labels (true), speed (1), locked (false;
     *  also PlayerData's `locked: true`: the study's trials, docs/study.md). */
    create(element, data, options) {
      return new Player(element, data, options);
    },
    decode,
  };
})();
