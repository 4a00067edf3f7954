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
    // A panel's traces as drawn: the series' names in drawing order (the
    // last on top), its value range, the peak the scale came from, the warm-ups.
    traces: label => {
      const p = view.panels.find(x => x.label === label);
      return p && p.traces ? { labels: p.traces.getLabels(), valueRange: p.valueRange, peak: p.scalePeak, warmups: p.warmups,
                               rows: p.rows } : null;
    },
    montage: () => (view.montage && !document.getElementById('montage').hidden ? {
      labels: view.montage.graph.getLabels(), rows: view.montage.rows, gains: view.montage.gains,
      ticks: Array.from(document.querySelectorAll('#montage .dygraph-axis-label-y')).map(e => e.textContent),
      range: view.montage.graph.xAxisRange(), height: document.querySelector('#montage .montage-plot').clientHeight,
    } : null),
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

  // A tick label that fits its axis on one line: 0.05, 20, 700, 3e-3, 2e+5
  // (dygraphs' own "3.00e-3" wrapped, and showed as "4.00e-").
  function compactNumber(v) {
    if (v === 0) return '0';
    const a = Math.abs(v);
    if (a >= 0.01 && a < 1e4) return String(Number(v.toPrecision(2)));
    return v.toExponential(0).replace('e+', 'e');
  }

  // The largest 1, 2 or 5 times a power of ten not above x.
  function niceStep(x) {
    const decade = Math.pow(10, Math.floor(Math.log10(x)));
    const m = x / decade;
    return (m >= 5 ? 5 : m >= 2 ? 2 : 1) * decade;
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
      'blue = trigger, green = guard note, grey = the chain\'s warm-up (left out of the scale). ' +
      'Spectra: Welch, computed by the daemon every second over the last 4 s.';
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

  function marksUnderlay(ctx, area, g, warmupSpans) {
    const fs = view.hello.fs;
    const range = g.xAxisRange();
    const x = t => g.toDomXCoord(t);
    // The warm-up: grey, named.
    for (const [a, b] of warmupSpans || []) {
      if (b / fs < range[0] || a / fs > range[1]) continue;
      const left = Math.max(area.x, x(a / fs)), right = Math.min(area.x + area.w, x(b / fs));
      ctx.fillStyle = 'rgba(120,120,120,0.12)';
      ctx.fillRect(left, area.y, right - left, area.h);
      ctx.fillStyle = 'rgba(80,80,80,0.9)';
      ctx.font = '11px sans-serif';
      if (right - left > 60) ctx.fillText('warm-up', left + 4, area.y + 12);
    }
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

  // Drawn later is drawn on top: the reference below the inner signal, the
  // cleaned output above both (the reference used to hide the inner trace).
  const drawOrder = { reference: 0, signal: 1, remover: 2, output: 3 };

  // The samples where the channel's chain is still warming up: from the
  // start, and after each restart, its warm-up (the guard's, the net's
  // first steps), which the scale ignores and the traces mark.
  function warmups(c) {
    const w = c.warmup_samples || 0;
    if (!w) return [];
    const spans = [[0, w]];
    for (const gap of view.marks.gaps) if (!gap.bridged) spans.push([gap.first + gap.count, gap.first + gap.count + w]);
    return spans;
  }

  function inWarmup(spans, sample) {
    return spans.some(([a, b]) => sample >= a && sample < b);
  }

  function drawTraces(panel) {
    const h = view.hello, c = panel.channel;
    const list = seriesOf(c).sort((a, b) => drawOrder[h.series[a].kind] - drawOrder[h.series[b].kind]);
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
    // The peak for the scale, over what lies outside the warm-ups (the
    // pre-filters' start transient would set it for the first seconds),
    // over everything where nothing does.
    const spans = warmups(c);
    const peakOf = skipWarmup => {
      let peak = 0;
      list.forEach((s, k) => {
        if (!shown(kinds[k])) return;
        for (let b = first; b < n; ++b) {
          if (skipWarmup && inWarmup(spans, store.starts[b])) continue;
          const lo = store.minmax[b][2 * (s - c.first_series)], hi = store.minmax[b][2 * (s - c.first_series) + 1];
          if (!Number.isNaN(lo)) peak = Math.max(peak, Math.abs(lo - means[k]), Math.abs(hi - means[k]));
        }
      });
      return peak;
    };
    const peak = peakOf(true) || peakOf(false);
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
    panel.rows = rows;
    // The value axis in whole 1-2-5 steps, a tick at each: three steps or
    // more each side of 0 (dygraphs' own ticker gave -200, 0, 200 on a 170 px panel).
    const step = niceStep(Math.max(peak * scale.factor * 1.05, 1e-9) / 3);
    const span = Math.max(1, Math.ceil(peak * scale.factor * 1.05 / step)) * step;
    const yTicks = [];
    for (let v = -span; v <= span + step / 2; v += step) yTicks.push({ v, label: compactNumber(Math.abs(v) < step / 2 ? 0 : v) });
    const options = {
      file: rows, labels, dateWindow: [tStart, tEnd], valueRange: [-span, span],
      visibility: kinds.map(k => shown(k)), colors: kinds.map(k => colours[k]),
      ylabel: scale.unit, xlabel: 's', legend: 'never', underlayCallback: (ctx, area, g) => marksUnderlay(ctx, area, g, spans),
      // A tick per 1-2-5 step about every 20 px: five or more on a 170 px panel at any window.
      axes: { x: { valueFormatter: v => v.toFixed(2) + ' s', pixelsPerLabel: 60 }, y: { ticker: () => yTicks } }, strokeWidth: 1,
    };
    panel.warmups = spans;
    panel.valueRange = [-span, span];
    panel.scalePeak = peak * scale.factor;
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
                      ylabel: unit + '²/Hz', xlabel: 'Hz', legend: 'never', strokeWidth: 1,
                      axes: { y: { axisLabelFormatter: compactNumber, axisLabelWidth: 44 } } };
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

  // ------------------------------------------------------------ montage
  // Every channel's cleaned output (and, ticked, its inner signal beneath)
  // on one time axis, one band per channel from the top, each without its
  // mean over the window. The scale: "shared" makes the median channel's
  // peak reach half a band (a louder one crosses into its neighbours', as on
  // paper), "each channel" scales every channel to its own peak, or a fixed
  // ±value per band.
  function montageOn() {
    const box = document.getElementById('show-montage');
    return box ? box.checked : false;
  }

  function drawMontage() {
    const box = document.getElementById('montage');
    if (!montageOn()) { box.hidden = true; return; }
    box.hidden = false;
    const h = view.hello, N = h.channels.length;
    const plot = box.querySelector('.montage-plot');
    const height = Math.round(Math.min(0.8 * window.innerHeight, Math.max(300, 40 * N)));
    if (plot.style.height !== height + 'px') plot.style.height = height + 'px';
    let tEnd = -Infinity;
    view.data.forEach(store => {
      if (store.starts.length) tEnd = Math.max(tEnd, (store.starts[store.starts.length - 1] + h.bucket_samples) / h.fs);
    });
    if (!Number.isFinite(tEnd)) return;
    const tStart = tEnd - view.windowSeconds;
    const withSignal = shown('signal');
    // Per channel: the output's (and the signal's) slot, mean and peak in the window.
    const picks = h.channels.map((c, k) => {
      const out = seriesOf(c).find(s => h.series[s].kind === 'output') - c.first_series;
      const sig = seriesOf(c).find(s => h.series[s].kind === 'signal') - c.first_series;
      const store = view.data[k], spans = warmups(c);
      const slots = withSignal ? [sig, out] : [out];
      const means = slots.map(() => 0), counts = slots.map(() => 0);
      let peakAll = 0, peakOut = 0;
      for (let b = 0; b < store.starts.length; ++b) {
        if (store.starts[b] / h.fs < tStart) continue;
        slots.forEach((q, i) => {
          const lo = store.minmax[b][2 * q], hi = store.minmax[b][2 * q + 1];
          if (!Number.isNaN(lo)) { means[i] += (lo + hi) / 2; ++counts[i]; }
        });
      }
      slots.forEach((q, i) => { means[i] = counts[i] ? means[i] / counts[i] : 0; });
      for (let b = 0; b < store.starts.length; ++b) {
        if (store.starts[b] / h.fs < tStart) continue;
        const warm = inWarmup(spans, store.starts[b]);
        slots.forEach((q, i) => {
          const lo = store.minmax[b][2 * q], hi = store.minmax[b][2 * q + 1];
          if (Number.isNaN(lo)) return;
          const p = Math.max(Math.abs(lo - means[i]), Math.abs(hi - means[i]));
          if (!warm) peakOut = Math.max(peakOut, p);
          peakAll = Math.max(peakAll, p);
        });
      }
      return { slots, means, peak: peakOut || peakAll, store };
    });
    const mode = document.getElementById('montage-scale').value;
    const peaks = picks.map(p => p.peak).filter(p => p > 0).sort((a, b) => a - b);
    const median = peaks.length ? peaks[Math.floor(peaks.length / 2)] : 1;
    const half = mode === 'shared' ? median : mode === 'each' ? null : Number(mode);
    const gains = picks.map(p => 0.5 / ((half === null ? p.peak : half) || 1));
    // One row pair (minimum, maximum) per group of buckets: at most a group per pixel.
    const width = Math.max(200, plot.clientWidth || 1000);
    const perWindow = view.windowSeconds * h.fs / h.bucket_samples;
    const merge = Math.max(1, Math.ceil(perWindow / width));
    const groupSamples = merge * h.bucket_samples;
    const columns = picks.reduce((n, p) => n + p.slots.length, 0);
    const groups = new Map();
    let column = 0;
    picks.forEach((p, k) => {
      const offset = N - 1 - k;
      p.slots.forEach((q, i) => {
        for (let b = 0; b < p.store.starts.length; ++b) {
          const start = p.store.starts[b];
          if (start / h.fs < tStart) continue;
          const lo = p.store.minmax[b][2 * q], hi = p.store.minmax[b][2 * q + 1];
          if (Number.isNaN(lo)) continue;
          const g = Math.floor(start / groupSamples);
          let row = groups.get(g);
          if (!row) { row = { lows: new Array(columns).fill(null), highs: new Array(columns).fill(null) }; groups.set(g, row); }
          const a = offset + (lo - p.means[i]) * gains[k], z = offset + (hi - p.means[i]) * gains[k];
          if (row.lows[column] === null || a < row.lows[column]) row.lows[column] = a;
          if (row.highs[column] === null || z > row.highs[column]) row.highs[column] = z;
        }
        ++column;
      });
    });
    const keys = Array.from(groups.keys()).sort((a, b) => a - b);
    const rows = [];
    keys.forEach((g, j) => {
      const t = g * groupSamples / h.fs;
      if (j > 0 && g - keys[j - 1] > 1) rows.push([(keys[j - 1] + 1) * groupSamples / h.fs].concat(new Array(columns).fill(null)));
      rows.push([t].concat(groups.get(g).lows));
      rows.push([t + groupSamples / h.fs / 2].concat(groups.get(g).highs));
    });
    const labels = ['t'], colors = [];
    picks.forEach((p, k) => p.slots.forEach((q, i) => {
      const kind = withSignal && i === 0 ? 'signal' : 'output';
      labels.push(h.channels[k].label + ' ' + kindNames[kind]);
      colors.push(colours[kind]);
    }));
    const ticks = h.channels.map((c, k) => ({ v: N - 1 - k, label: c.label }));
    const options = {
      file: rows.length ? rows : [[tStart].concat(new Array(columns).fill(null))], labels, colors,
      dateWindow: [tStart, tEnd], valueRange: [-0.75, N - 0.25], legend: 'never', strokeWidth: 1, xlabel: 's',
      axes: { y: { ticker: () => ticks, axisLabelWidth: 70 }, x: { pixelsPerLabel: 60 } },
      underlayCallback: (ctx, area, g) => marksUnderlay(ctx, area, g, warmups(h.channels[0])),
    };
    if (!view.montage || view.montage.columns !== columns) {
      if (view.montage) view.montage.graph.destroy();
      view.montage = { graph: new Dygraph(plot, options.file, options), columns };
    } else {
      view.montage.graph.updateOptions(options);
    }
    view.montage.rows = rows;
    view.montage.gains = gains;
    const unitOf = c => scaleFor(c.unit, half === null ? median : half);
    const c0 = h.channels[0];
    box.querySelector('.montage-note').textContent = 'montage: ' + N + ' channels, the cleaned output' +
      (withSignal ? ' over the inner signal (grey)' : '') + '; half a band = ' +
      (half === null ? 'each channel\'s own peak' : (half * unitOf(c0).factor).toPrecision(3) + ' ' + unitOf(c0).unit) +
      (mode === 'shared' ? ' (the median channel\'s peak)' : '');
  }

  function render() {
    if (!view.hello) return;
    const began = performance.now();
    try { renderNow(); } finally { view.renderTimes.push(performance.now() - began); if (view.renderTimes.length > 50) view.renderTimes.shift(); }
  }

  function renderNow() {
    if (!view.paused) {
      drawMontage();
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
      const list = view.panels.filter(p => p.visible || montageOn()).map(p => p.index);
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
          if (view.montage) { view.montage.graph.destroy(); view.montage = null; }
          document.getElementById('show-montage').checked = m.channels.length >= 4;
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
  document.getElementById('show-montage').addEventListener('change', () => { tellVisible(); render(); });
  document.getElementById('montage-scale').addEventListener('change', () => render());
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
