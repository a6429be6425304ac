// polard's live page (docs/web.md, "The live page"): the MJPEG stream of the chosen view,
// its colour key, the status once a second, S0/AoLP/DoLP at a clicked pixel, snapshots.
// Every request carries the page's own ?token= (polard's [http] token_file).
'use strict';

(function () {
  const token = new URLSearchParams(window.location.search).get('token');
  function url(path, params) {
    const q = new URLSearchParams(params || {});
    if (token) q.set('token', token);
    const s = q.toString();
    return path + (s ? '?' + s : '');
  }
  const $ = (id) => document.getElementById(id);
  const image = $('live-image');
  const select = $('view-select');
  const readout = $('pixel-readout');

  // A field of the status JSON (proto3 JSON: 64-bit integers are strings, zeros are left out).
  function num(v) {
    const n = Number(v);
    return Number.isFinite(n) ? n : 0;
  }
  function show(id, value, text) {
    const e = $(id);
    e.dataset.value = String(value);
    e.textContent = text;
  }

  // --- the view and its colour key -------------------------------------------------------
  // The colours of views/view_colours.cpp: AoLP -90°..90° once around the HSV hue wheel
  // (hue = 2 * (AoLP + 90°): -90° red, 0° cyan), DoLP through viridis, intensity grey.
  function aolpHue(deg) { return 2 * (deg + 90); }
  function drawKeys() {
    const wheel = $('key-aolp').getContext('2d');
    const cx = 60, cy = 60;
    for (let a = -90; a < 90; a += 1) {
      // AoLP a is drawn at angle a (and a + 180°: an axis has two ends), counter-clockwise.
      for (const turn of [0, 180]) {
        const t0 = -((a + turn) * Math.PI) / 180, t1 = -((a + 1.5 + turn) * Math.PI) / 180;
        wheel.beginPath();
        wheel.moveTo(cx, cy);
        wheel.arc(cx, cy, 56, t1, t0);
        wheel.closePath();
        wheel.fillStyle = 'hsl(' + aolpHue(a) + ',100%,50%)';
        wheel.fill();
      }
    }
    wheel.fillStyle = '#fff';
    wheel.font = '10px sans-serif';
    wheel.fillText('0°', 104, 63);
    wheel.fillText('90°', 52, 12);
    wheel.fillText('45°', 92, 25);
    wheel.fillText('-45°', 88, 104);
    const comp = $('key-composite').getContext('2d');
    const w = comp.canvas.width, h = comp.canvas.height;
    for (let x = 0; x < w; ++x) {
      const g = comp.createLinearGradient(0, h, 0, 0);
      g.addColorStop(0, 'hsl(0,0%,50%)');
      g.addColorStop(1, 'hsl(' + aolpHue(-90 + (180 * x) / w) + ',100%,50%)');
      comp.fillStyle = g;
      comp.fillRect(x, 0, 1, h);
    }
    comp.fillStyle = '#000';
    comp.font = '10px sans-serif';
    comp.fillText('AoLP −90° → 90°, DoLP 0 ↓ 1 ↑', 4, h - 4);
  }
  function chooseView(view) {
    image.src = url('stream.mjpg', { view: view });
    for (const k of document.querySelectorAll('.key'))
      k.hidden = k.dataset.view !== view;
    image.dataset.view = view;
  }
  select.addEventListener('change', () => chooseView(select.value));
  // A stream that ends (polard restarted, or this tab was too slow and was disconnected)
  // is opened again after a pause.
  image.addEventListener('error', () => setTimeout(() => chooseView(select.value), 2000));

  // --- status once a second --------------------------------------------------------------
  const stateNames = {
    CAMERA_STATE_IDLE: 'idle', CAMERA_STATE_OPENED: 'opened', CAMERA_STATE_STREAMING: 'streaming',
    CAMERA_STATE_LOST: 'lost', CAMERA_STATE_REOPENING: 'reopening',
  };
  async function pollStatus() {
    try {
      const r = await fetch(url('api/status'), { cache: 'no-store' });
      if (!r.ok) throw new Error('HTTP ' + r.status + ': ' + (await r.text()));
      const s = await r.json();
      const state = s.state || 'CAMERA_STATE_UNSPECIFIED';
      show('status-state', state, (stateNames[state] || state) + (s.last_error && state !== 'CAMERA_STATE_STREAMING' ? ' (' + s.last_error + ')' : ''));
      show('status-fps-in', num(s.fps_in), num(s.fps_in).toFixed(1));
      show('status-fps-out', num(s.fps_out), num(s.fps_out).toFixed(1));
      show('status-frames-published', num(s.frames_published), String(num(s.frames_published)));
      const drops = s.drops || {};
      let total = 0;
      const causes = [];
      for (const [cause, n] of Object.entries(drops)) {
        total += num(n);
        if (num(n)) causes.push(cause.replace(/_/g, ' ') + ' ' + num(n));
      }
      show('status-drops', total, total ? total + ' (' + causes.join(', ') + ')' : '0');
      const lat = s.latency || {};
      show('status-latency-p50', num(lat.p50_ns) / 1e6, (num(lat.p50_ns) / 1e6).toFixed(1));
      show('status-latency-p99', num(lat.p99_ns) / 1e6, (num(lat.p99_ns) / 1e6).toFixed(1));
      if (s.camera_temperature_c !== undefined)
        show('status-temperature', num(s.camera_temperature_c), num(s.camera_temperature_c).toFixed(1) + ' °C');
      else
        show('status-temperature', '', 'n/a');
      const http = s.http || {};
      show('status-viewers', num(http.viewers), num(http.viewers) + ' of ' + num(http.max_viewers));
      if (s.camera && s.camera.serial) $('camera-serial').textContent = s.camera.serial;
      $('status-error').textContent = '';
    } catch (e) {
      $('status-error').textContent = 'status: ' + e.message;
    }
  }

  // --- a pixel ---------------------------------------------------------------------------
  // The picture is the frame downscaled; /api/pixel takes full-resolution coordinates, and
  // its reply says the frame's size, which maps a click on the picture to them.
  let frameSize = null;
  async function askPixel(x, y) {
    const r = await fetch(url('api/pixel', { x: x, y: y }), { cache: 'no-store' });
    const text = await r.text();
    if (!r.ok) throw new Error(text.trim());
    return JSON.parse(text);
  }
  image.addEventListener('click', async (ev) => {
    try {
      if (!frameSize) {
        const probe = await askPixel(0, 0);
        frameSize = { width: probe.width, height: probe.height };
      }
      const rect = image.getBoundingClientRect();
      const x = Math.min(frameSize.width - 1, Math.max(0, Math.floor(((ev.clientX - rect.left) / rect.width) * frameSize.width)));
      const y = Math.min(frameSize.height - 1, Math.max(0, Math.floor(((ev.clientY - rect.top) / rect.height) * frameSize.height)));
      const p = await askPixel(x, y);
      frameSize = { width: p.width, height: p.height };
      readout.dataset.value = JSON.stringify(p);
      readout.dataset.x = p.x;
      readout.dataset.y = p.y;
      readout.dataset.s0 = p.s0;
      readout.dataset.aolpDeg = p.aolp_deg;
      readout.dataset.dolp = p.dolp;
      readout.textContent = p.x + ', ' + p.y + ': S0 ' + p.s0.toFixed(4) + ', AoLP ' + p.aolp_deg.toFixed(1) +
        '°, DoLP ' + p.dolp.toFixed(3) + ' (frame ' + p.frame_id + ', view downscaled ' + p.downscale + '×)';
    } catch (e) {
      frameSize = null;
      readout.dataset.value = '';
      readout.textContent = 'pixel: ' + e.message;
    }
  });

  // --- snapshot --------------------------------------------------------------------------
  $('snapshot-button').addEventListener('click', () => {
    const a = document.createElement('a');
    a.href = url('snapshot.zip');
    a.download = '';
    document.body.appendChild(a);
    a.click();
    a.remove();
    $('snapshot-message').textContent = 'snapshot requested';
  });

  drawKeys();
  chooseView(select.value);
  pollStatus();
  setInterval(pollStatus, 1000);
})();
