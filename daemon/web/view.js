// dnfkitd's live view: the daemon's WebSocket (daemon/web_sink.hpp for the
// messages) drawn with dygraphs. The daemon decimates (min/max per bucket,
// about one bucket per pixel of a 10 s trace) and computes the spectra; the
// page only keeps the last 10 s and draws what is on screen.
'use strict';

(function () {
  const params = new URLSearchParams(location.search);
  const token = params.get('token') || '';
  const colours = { signal: '#888888', reference: '#7fb2e5', output: '#12346b', remover: '#c0392b' };
  const kindNames = { signal: 'inner signal', reference: 'reference', output: 'cleaned', remover: 'remover' };

  const view = {
    hello: null,
    data: [],          // per channel: {starts: each bucket's first sample, minmax: each bucket's Float32Array [series][2]}
    lastSample: -1,
    lastValues: [],
    spectra: null,     // {frequencies, channels: [{signal, output}]}
    marks: { gaps: [], triggers: [], notes: [], restarts: 0, bridged: 0 },
    status: null,
    messages: 0,
    paused: false,
    windowSeconds: 10,
    panels: [],
    previousDistance: {},
    renderTimes: [],   // ms of the last redraws
    messageTimes: [],  // ms spent taking the last messages
  };

  // What the page holds, for people debugging it and for the browser test.
  window.dnfkitView = {
    connected: false,
    refused: false,
    channels: () => (view.hello ? view.hello.channels.map(c => c.label) : []),
    latest: () => ({
      sample: view.lastSample,
      series: view.hello ? view.hello.series.map((s, i) => ({
        channel: view.hello.channels[s.channel].label, kind: s.kind, source: s.source, value: view.lastValues[i],
      })) : [],
    }),
    buckets: label => {
      const i = view.hello ? view.hello.channels.findIndex(c => c.label === label) : -1;
      return i < 0 ? 0 : view.data[i].starts.length;
    },
    shownWindow: label => {
      const p = view.panels.find(x => x.label === label);
      return p && p.traces ? p.traces.xAxisRange() : null;
    },
    spectrum: label => {
      if (!view.spectra || !view.hello) return null;
      const i = view.hello.channels.findIndex(c => c.label === label);
      if (i < 0) return null;
      const s = view.spectra.channels[i];
      if (!s) return null;
      return { frequencies: Array.from(view.spectra.frequencies), signal: Array.from(s.signal), output: Array.from(s.output) };
    },
    marks: () => view.marks,
    hello: () => view.hello,
    status: () => view.status,
    messages: () => view.messages,
    colours: () => Object.assign({}, colours),
    costs: () => ({ render: view.renderTimes.slice(), take: view.messageTimes.slice(),
                    visible: view.panels.filter(p => p.visible).length }),
  };

  // A unit for a span of values in volts: uV, mV or V.
  function scaleFor(unit, peak) {
    if (unit !== 'V') return { factor: 1, unit: unit || '' };
    if (peak < 1e-3) return { factor: 1e6, unit: 'µV' };
    if (peak < 1) return { factor: 1e3, unit: 'mV' };
    return { factor: 1, unit: 'V' };
  }

  function shown(kind) {
    const box = document.getElementById('show-' + kind);
    return box ? box.checked : true;
  }

  function buildPanels() {
    const main = document.getElementById('channels');
    main.innerHTML = '';
    view.panels = [];
    const h = view.hello;
    document.getElementById('stream-id').textContent = h.stream_id + ' · ' + h.fs + ' Hz';
    const delays = h.channels.map(c => c.delay_samples);
    document.getElementById('legend-note').textContent =
      'Traces: each ' + h.bucket_samples + ' sample(s) drawn from their minimum to their maximum (spikes kept); the inner signal and reference ' +
      'are delayed by the DNF\'s delay (' + Array.from(new Set(delays)).join(', ') + ' samples) to line up with the ' +
      'output, and drawn without their mean over the window. Marks: red = gap (restarted), orange = gap (bridged), ' +
      'blue = trigger, green = guard note. Spectra: Welch, computed by the daemon every second over the last 4 s.';
    h.channels.forEach((c, index) => {
      const div = document.createElement('section');
      div.className = 'channel';
      div.dataset.label = c.label;
      div.innerHTML = '<h2></h2> <span class="state"></span><div class="plots"><div class="traces"></div>' +
                      '<div class="spectrum"></div></div>';
      div.querySelector('h2').textContent = c.label;
      main.appendChild(div);
      const panel = { label: c.label, index, channel: c, div, traces: null, spectrum: null, visible: false };
      view.panels.push(panel);
      new IntersectionObserver(entries => {
        panel.visible = entries.some(e => e.isIntersecting);
        tellVisible();
      }, { rootMargin: '200px' }).observe(div);
    });
  }

  function seriesOf(c) {
    const all = [];
    for (let s = c.first_series; s < c.first_series + c.series; ++s) all.push(s);
    return all;
  }

  function marksUnderlay(ctx, area, g) {
    const fs = view.hello.fs;
    const range = g.xAxisRange();
    const x = t => g.toDomXCoord(t);
    for (const gap of view.marks.gaps) {
      const a = gap.first / fs, b = (gap.first + gap.count) / fs;
      if (b < range[0] || a > range[1]) continue;
      ctx.fillStyle = gap.bridged ? 'rgba(230,140,0,0.35)' : 'rgba(200,0,0,0.35)';
      const left = x(a);
      ctx.fillRect(left, area.y, Math.max(2, x(b) - left), area.h);
    }
    ctx.fillStyle = 'rgba(0,90,220,0.8)';
    for (const t of view.marks.triggers) ctx.fillRect(x(t / fs), area.y, 1.5, area.h);
    ctx.fillStyle = 'rgba(0,150,60,0.8)';
    for (const n of view.marks.notes) ctx.fillRect(x(n.sample / fs), area.y, 1.5, area.h);
  }

  function drawTraces(panel) {
    const h = view.hello, c = panel.channel;
    const list = seriesOf(c);
    const store = view.data[panel.index];
    const n = store.starts.length;
    if (n === 0) return;
    const tEnd = (store.starts[n - 1] + h.bucket_samples) / h.fs;
    const tStart = tEnd - view.windowSeconds;
    let first = 0;
    while (first < n && store.starts[first] / h.fs < tStart) ++first;
    // Means over the window (of the inputs: their DC offset) and the peak, for the axis' unit.
    const kinds = list.map(s => h.series[s].kind);
    const means = list.map((s, k) => {
      if (kinds[k] !== 'signal' && kinds[k] !== 'reference') return 0;
      let sum = 0, count = 0;
      for (let b = first; b < n; ++b) {
        const lo = store.minmax[b][2 * (s - c.first_series)], hi = store.minmax[b][2 * (s - c.first_series) + 1];
        if (!Number.isNaN(lo)) { sum += (lo + hi) / 2; ++count; }
      }
      return count ? sum / count : 0;
    });
    let peak = 0;
    list.forEach((s, k) => {
      if (!shown(kinds[k])) return;
      for (let b = first; b < n; ++b) {
        const lo = store.minmax[b][2 * (s - c.first_series)], hi = store.minmax[b][2 * (s - c.first_series) + 1];
        if (!Number.isNaN(lo)) peak = Math.max(peak, Math.abs(lo - means[k]), Math.abs(hi - means[k]));
      }
    });
    const scale = scaleFor(c.unit, peak);
    // At most one bucket per pixel: neighbouring buckets merge (min of the
    // minima, max of the maxima), and each is drawn as its minimum then its
    // maximum, one line through both (as an oscilloscope draws a min/max
    // decimation): a one-sample spike still reaches the screen.
    const width = Math.max(100, panel.div.querySelector('.traces').clientWidth || 800);
    const merge = Math.max(1, Math.ceil((n - first) / width));
    const half = merge * h.bucket_samples / h.fs / 2;
    const rows = [];
    const lows = new Array(list.length), highs = new Array(list.length);
    for (let b = first; b < n; b += merge) {
      if (b > first && store.starts[b] - store.starts[b - 1] > h.bucket_samples) {
        rows.push([store.starts[b - 1] / h.fs + h.bucket_samples / h.fs].concat(list.map(() => null)));  // a gap: no line across
      }
      const end = Math.min(n, b + merge);
      list.forEach((s, k) => {
        let lo = NaN, hi = NaN;
        for (let q = b; q < end; ++q) {
          const a = store.minmax[q][2 * (s - c.first_series)], z = store.minmax[q][2 * (s - c.first_series) + 1];
          if (Number.isNaN(a)) continue;
          if (Number.isNaN(lo) || a < lo) lo = a;
          if (Number.isNaN(hi) || z > hi) hi = z;
        }
        lows[k] = Number.isNaN(lo) ? null : (lo - means[k]) * scale.factor;
        highs[k] = Number.isNaN(hi) ? null : (hi - means[k]) * scale.factor;
      });
      const t = store.starts[b] / h.fs;
      rows.push([t].concat(lows));
      rows.push([t + half].concat(highs));
    }
    const labels = ['t'].concat(list.map(s => {
      const x = h.series[s];
      return kindNames[x.kind] + (x.kind === 'reference' || x.kind === 'signal' ? ' (' + x.source + ')' : '');
    }));
    const span = Math.max(peak * scale.factor * 1.05, 1e-9);
    const options = {
      file: rows, labels, dateWindow: [tStart, tEnd], valueRange: [-span, span],
      visibility: kinds.map(k => shown(k)), colors: kinds.map(k => colours[k]),
      ylabel: scale.unit, xlabel: 's', legend: 'never', underlayCallback: marksUnderlay,
      axes: { x: { valueFormatter: v => v.toFixed(2) + ' s' } }, strokeWidth: 1,
    };
    if (!panel.traces) {
      panel.traces = new Dygraph(panel.div.querySelector('.traces'), rows, options);
    } else {
      panel.traces.updateOptions(options);
    }
    const offsets = list.map((s, k) => (means[k] !== 0 ? kindNames[kinds[k]] + ' offset ' +
                                        (means[k] * scaleFor(c.unit, Math.abs(means[k])).factor).toFixed(1) + ' ' +
                                        scaleFor(c.unit, Math.abs(means[k])).unit : null)).filter(Boolean);
    panel.offsets = offsets.join(', ');
  }

  function drawSpectrum(panel) {
    if (!view.spectra || panel.div.classList.contains('no-spectra')) return;
    const s = view.spectra.channels[panel.index];
    if (!s) return;
    const unit = panel.channel.unit === 'V' ? 'µV' : panel.channel.unit;
    const f2 = panel.channel.unit === 'V' ? 1e12 : 1;
    const rows = [];
    for (let k = 1; k < view.spectra.frequencies.length; ++k) {
      const a = s.signal[k] * f2, b = s.output[k] * f2;
      rows.push([view.spectra.frequencies[k], a > 0 ? a : null, b > 0 ? b : null]);
    }
    const options = { file: rows, labels: ['Hz', 'inner signal', 'cleaned'], logscale: true, colors: [colours.signal, colours.output],
                      ylabel: unit + '²/Hz', xlabel: 'Hz', legend: 'never', strokeWidth: 1 };
    if (!panel.spectrum) {
      panel.spectrum = new Dygraph(panel.div.querySelector('.spectrum'), rows, options);
    } else {
      panel.spectrum.updateOptions(options);
    }
  }

  function describeChannel(panel) {
    const st = view.status && view.status.metadata ? view.status.metadata.counters : null;
    const parts = [];
    if (st) {
      const harm = st.do_no_harm ? st.do_no_harm[panel.label] : null;
      if (harm) {
        parts.push('guard ' + (harm.guard ? 'applies ' + Math.round(100 * harm.applied) + ' %' : 'off') +
                   ' · signal-band SNR ' + harm.signal_band_snr);
        parts.push(harm.warning ? '<span class="warn">do-no-harm: WARNING, the output probably loses signal</span>' : 'do-no-harm: fine');
      }
      const div = st.divergence_events ? st.divergence_events[panel.label] : 0;
      parts.push(div ? '<span class="warn">' + div + ' divergence(s)</span>' : 'no divergence');
      const w = st.weight_distance ? st.weight_distance[panel.label] : null;
      if (w) {
        const total = w.reduce((a, b) => a + b, 0);
        const before = view.previousDistance[panel.label];
        view.previousDistance[panel.label] = total;
        parts.push('weights moved ' + total.toPrecision(3) + (before !== undefined ? ' (' + (total - before >= 0 ? '+' : '') +
                   (total - before).toPrecision(2) + '/s)' : ''));
      }
    }
    parts.push('gaps bridged ' + view.marks.bridged + ', restarts ' + view.marks.restarts);
    if (panel.offsets) parts.push(panel.offsets);
    panel.div.querySelector('.state').innerHTML = parts.join(' · ');
  }

  function describeStatus() {
    const s = view.status;
    if (!s || !s.metadata) return;
    const c = s.metadata.counters;
    const source = s.metadata.source ? s.metadata.source.type + ' ' + s.metadata.source.origin : '';
    // "recording rec.bdf (1.20 MB)"; another state is named: "recording stopped rec.bdf".
    const rec = c.recording ? (c.recording.state === 'recording' ? '' : c.recording.state + ' ') + c.recording.file +
                (s.recording_bytes !== undefined && s.recording_bytes !== null ? ' (' + (s.recording_bytes / 1e6).toFixed(2) + ' MB)' : '') : 'off';
    const handling = c.frame_handling_ms;
    const parts = [
      'source ' + source, s.metadata.fs + ' Hz', 'frames ' + c.samples_received,
      (c.samples_lost ? '<span class="bad">lost ' + c.samples_lost + '</span>' : 'lost 0'),
      'stream clients ' + (s.metadata.clients ? s.metadata.clients.length : 0),
      'viewers ' + (c.web ? c.web.viewers : '?'), 'recording ' + rec,
      'handling p50 ' + handling.p50.toFixed(3) + ' ms, p99 ' + handling.p99.toFixed(3) + ' ms',
    ];
    if (view.paused) parts.unshift('<span class="bad">PAUSED</span>');
    document.getElementById('status').innerHTML = parts.join(' · ');
  }

  function render() {
    if (!view.hello) return;
    const began = performance.now();
    try { renderNow(); } finally { view.renderTimes.push(performance.now() - began); if (view.renderTimes.length > 50) view.renderTimes.shift(); }
  }

  function renderNow() {
    if (!view.paused) {
      for (const p of view.panels) {
        if (!p.visible && p.traces) continue;  // off screen: drawn when scrolled to
        drawTraces(p);
      }
    }
    if (view.statusShown !== view.status || view.marksShown !== view.marks) {
      for (const p of view.panels) {
        if (p.visible || !p.described) { describeChannel(p); p.described = true; }
      }
      describeStatus();
      view.statusShown = view.status;
      view.marksShown = view.marks;
    }
  }

  function renderSpectra() {
    if (view.paused) return;
    for (const p of view.panels) {
      if (!p.visible && p.spectrum) continue;
      drawSpectrum(p);
    }
  }

  function takeTraces(buffer) {
    const d = new DataView(buffer);
    const series = d.getUint32(4, true), buckets = d.getUint32(8, true), count = d.getUint32(12, true);
    let at = 16;
    const list = [];
    for (let k = 0; k < count; ++k, at += 4) list.push(d.getUint32(at, true));
    if (count % 2 === 1) at += 4;
    view.lastSample = d.getFloat64(at, true); at += 8;
    const global = [];  // the message's series as the hello numbers them
    for (const c of list) {
      const ch = view.hello.channels[c];
      for (let k = 0; k < ch.series; ++k) global.push(ch.first_series + k);
    }
    for (let s = 0; s < series; ++s, at += 8) view.lastValues[global[s]] = d.getFloat64(at, true);
    const starts = [];
    for (let b = 0; b < buckets; ++b, at += 8) starts.push(d.getFloat64(at, true));
    const all = new Float32Array(buffer.slice(at, at + 8 * series * buckets));
    const keep = Math.ceil(view.hello.history_seconds * view.hello.fs / view.hello.bucket_samples) + 1;
    let offset = 0;  // the channel's first series in the message
    for (const c of list) {
      const n = view.hello.channels[c].series, store = view.data[c];
      for (let b = 0; b < buckets; ++b) {
        if (store.starts.length && starts[b] <= store.starts[store.starts.length - 1]) continue;  // already held
        store.starts.push(starts[b]);
        store.minmax.push(all.slice(2 * (series * b + offset), 2 * (series * b + offset + n)));
      }
      if (store.starts.length > keep) {
        store.starts.splice(0, store.starts.length - keep);
        store.minmax.splice(0, store.minmax.length - keep);
      }
      offset += n;
    }
  }

  function takeSpectra(buffer) {
    const d = new DataView(buffer);
    const count = d.getUint32(4, true), bins = d.getUint32(8, true);
    let at = 16;
    const list = [];
    for (let k = 0; k < count; ++k, at += 4) list.push(d.getUint32(at, true));
    if (count % 2 === 1) at += 4;
    const all = new Float32Array(buffer.slice(at));
    if (!view.spectra) view.spectra = { frequencies: null, channels: [] };
    view.spectra.frequencies = all.subarray(0, bins);
    list.forEach((c, k) => {
      const base = bins + 2 * k * bins;
      view.spectra.channels[c] = { signal: all.subarray(base, base + bins), output: all.subarray(base + bins, base + 2 * bins) };
    });
  }

  // The daemon sends the channels on screen only: tell it which they are.
  let socket = null, visibleTold = '', visibleTimer = null;
  function tellVisible() {
    if (visibleTimer) return;
    visibleTimer = setTimeout(() => {
      visibleTimer = null;
      const list = view.panels.filter(p => p.visible).map(p => p.index);
      const text = JSON.stringify({ visible: list });
      if (socket && socket.readyState === WebSocket.OPEN && text !== visibleTold) {
        socket.send(text);
        visibleTold = text;
      }
    }, 100);
  }

  function connect() {
    const ws = socket = new WebSocket((location.protocol === 'https:' ? 'wss://' : 'ws://') + location.host + '/ws' +
                             (token ? '?token=' + encodeURIComponent(token) : ''));
    ws.binaryType = 'arraybuffer';
    ws.onopen = () => { window.dnfkitView.connected = true; visibleTold = ''; };
    ws.onmessage = e => {
      const began = performance.now();
      try { take(e); } finally { view.messageTimes.push(performance.now() - began); if (view.messageTimes.length > 50) view.messageTimes.shift(); }
    };
    const take = e => {
      ++view.messages;
      if (typeof e.data === 'string') {
        const m = JSON.parse(e.data);
        if (m.type === 'hello') {
          view.hello = m;
          view.data = m.channels.map(() => ({ starts: [], minmax: [] }));
          view.spectra = null;
          buildPanels();
          tellVisible();
        } else if (m.type === 'marks') {
          view.marks = m;
        } else if (m.type === 'status') {
          view.status = m;
        }
        return;
      }
      const type = new DataView(e.data).getUint32(0, true);
      if (type === 1) takeTraces(e.data);
      if (type === 2) { takeSpectra(e.data); renderSpectra(); }
    };
    ws.onclose = () => {
      window.dnfkitView.connected = false;
      document.getElementById('status').innerHTML = '<span class="bad">disconnected from the daemon; retrying…</span>';
      setTimeout(connect, 2000);
    };
  }

  document.getElementById('pause').addEventListener('click', e => {
    view.paused = !view.paused;
    e.target.textContent = view.paused ? 'Resume' : 'Pause';
  });
  // The colour key: each trace's switch carries a swatch of its colour.
  Object.keys(colours).forEach(kind => {
    const box = document.getElementById('show-' + kind);
    if (!box) return;
    const swatch = document.createElement('span');
    swatch.className = 'swatch';
    swatch.dataset.kind = kind;
    swatch.style.backgroundColor = colours[kind];
    box.parentNode.insertBefore(swatch, box.nextSibling);
  });
  document.getElementById('window').addEventListener('change', e => { view.windowSeconds = Number(e.target.value); });
  document.getElementById('show-spectra').addEventListener('change', e => {
    for (const p of view.panels) p.div.classList.toggle('no-spectra', !e.target.checked);
  });
  // A redraw five times a second at most: smooth enough, and cheap at 64
  // channels (one frame asked for at a time, so that a slow page skips
  // redraws instead of queueing them).
  let frameAsked = false;
  setInterval(() => {
    if (frameAsked) return;
    frameAsked = true;
    requestAnimationFrame(() => { frameAsked = false; render(); });
  }, 200);
  connect();
})();
