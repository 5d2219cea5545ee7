// The flight page of report/interactive.py: D holds the data (JSON), Plotly is inline.
(function () {
  const C = D.cols, n = C.t.length;
  const color = p => D.phase_colors[String(Math.round(p))] || '#bcbd22';
  const label = p => D.phase_labels[String(Math.round(p))] || ('program ' + p);
  // one trace per program run, so that the colours follow the program in control
  function byPhase(x, y, xaxis, yaxis, scale, hover) {
    const traces = []; let a = 0;
    for (let i = 1; i <= n; i++) {
      if (i === n || C.phase[i] !== C.phase[a]) {
        const b = Math.min(i + 1, n);
        traces.push({x: x.slice(a, b), y: y.slice(a, b).map(v => v === null ? null : v / scale), mode: 'lines',
          line: {color: color(C.phase[a]), width: 2}, name: label(C.phase[a]), legendgroup: String(C.phase[a]),
          showlegend: !traces.some(t => t.legendgroup === String(C.phase[a])) && xaxis === 'x',
          xaxis: xaxis, yaxis: yaxis, hovertemplate: hover});
        a = i;
      }
    }
    return traces;
  }
  const dr = C.downrange_m.map(v => v === null ? null : v / 1000);
  const prof = byPhase(dr, C.altitude_m, 'x', 'y', 1, 'downrange %{x:.3f} km<br>altitude %{y:.1f} m<extra>%{fullData.name}</extra>');
  const evx = [], evy = [], evt = [];
  for (const e of D.events) { const i = nearest(e.t); if (i >= 0 && dr[i] !== null) { evx.push(dr[i]); evy.push(C.altitude_m[i]); evt.push(e.name + ' at t = ' + e.t.toFixed(1) + ' s'); } }
  prof.push({x: evx, y: evy, text: evt, mode: 'markers', name: 'events', marker: {color: 'white', size: 7, line: {color: 'black', width: 1}},
    hovertemplate: '%{text}<extra></extra>'});
  prof.push({x: [dr[0]], y: [C.altitude_m[0]], mode: 'markers', name: 'LM', showlegend: false,
    marker: {symbol: 'triangle-up', size: 18, color: '#333', angle: 0}, hovertemplate: 'LM<extra></extra>'});
  const LM = prof.length - 1;
  const profLayout = {margin: {l: 60, r: 20, t: 30, b: 45}, title: {text: 'descent profile (altitude over downrange to the site)', font: {size: 13}},
    xaxis: {title: {text: 'downrange to the site [km]'}}, yaxis: {title: {text: 'altitude [m]'}},
    legend: {orientation: 'h', y: -0.2}, hovermode: 'closest', annotations: [], showlegend: true};
  Plotly.newPlot('profile', prof, profLayout, {responsive: true, displaylogo: false});

  const series = [].concat(
    byPhase(C.t, C.altitude_m, 'x', 'y', 1, 't %{x:.1f} s<br>altitude %{y:.1f} m<extra>%{fullData.name}</extra>'),
    byPhase(C.t, C.altitude_rate_mps, 'x', 'y2', 1, 't %{x:.1f} s<br>altitude rate %{y:.2f} m/s<extra>%{fullData.name}</extra>'),
    byPhase(C.t, C.thrust_pct, 'x', 'y3', 1, 't %{x:.1f} s<br>thrust %{y:.1f} %<extra>%{fullData.name}</extra>'),
    byPhase(C.t, C.pitch_deg, 'x', 'y4', 1, 't %{x:.1f} s<br>pitch %{y:.1f} deg<extra>%{fullData.name}</extra>'));
  series.push({x: C.t, y: C.thrust_cmd_pct, mode: 'lines', name: 'thrust command FC', line: {color: 'black', dash: 'dash', width: 1},
    xaxis: 'x', yaxis: 'y3', hovertemplate: 't %{x:.1f} s<br>FC %{y:.1f} %<extra></extra>'});
  const dom = k => [1 - (k + 1) * 0.25 + 0.04, 1 - k * 0.25];
  const seriesLayout = {margin: {l: 70, r: 20, t: 20, b: 45}, showlegend: false, hovermode: 'x',
    xaxis: {title: {text: 't from DPS ignition [s]'}, anchor: 'y4'},
    yaxis: {domain: dom(0), title: {text: 'altitude [m]'}}, yaxis2: {domain: dom(1), title: {text: 'alt. rate [m/s]'}},
    yaxis3: {domain: dom(2), title: {text: 'thrust [%]'}}, yaxis4: {domain: dom(3), title: {text: 'pitch [deg]'}},
    shapes: [{type: 'line', xref: 'x', yref: 'paper', x0: 0, x1: 0, y0: 0, y1: 1, line: {color: '#d62728', width: 1.5}}]};
  Plotly.newPlot('series', series, seriesLayout, {responsive: true, displaylogo: false});

  function nearest(t) { let best = -1, d = Infinity; for (let i = 0; i < n; i++) { const x = Math.abs(C.t[i] - t); if (x < d) { d = x; best = i; } } return best; }
  const fmt = (v, w) => { if (v === null || !isFinite(v)) return '-----'; const s = Math.abs(Math.round(v)).toString().padStart(w, '0'); return (v < 0 ? '-' : '+') + s; };
  const slider = document.getElementById('slider');
  slider.max = String(Math.max(n - 1, 0));
  function show(i) {
    i = Math.max(0, Math.min(n - 1, i | 0));
    const t = C.t[i], p = C.pitch_deg[i] === null ? 0 : C.pitch_deg[i], f = C.thrust_pct[i] === null ? 0 : C.thrust_pct[i];
    const x = dr[i], y = C.altitude_m[i];
    Plotly.restyle('profile', {x: [[x]], y: [[y]], 'marker.angle': [-p]}, [LM]);
    // the thrust vector: an arrow ending at the LM, along the thrust axis (pitch from the vertical,
    // leaning back against the motion), its length the thrust in % of rated (100 % = 80 px)
    const L = 0.8 * Math.max(f, 0), s = Math.sin(p * Math.PI / 180), c = Math.cos(p * Math.PI / 180);
    Plotly.relayout('profile', {annotations: [{x: x, y: y, xref: 'x', yref: 'y', ax: L * s, ay: L * c, showarrow: true,
      arrowhead: 2, arrowwidth: 2.5, arrowcolor: '#d62728', text: '', standoff: 9}]});
    Plotly.relayout('series', {'shapes[0].x0': t, 'shapes[0].x1': t});
    const ph = C.phase[i] === null ? 0 : Math.round(C.phase[i]);
    document.getElementById('prog').textContent = ph > 0 ? String(ph) : '63';
    document.getElementById('noun').textContent = ph >= 65 ? '60' : (ph === 64 ? '64' : '63');
    const vf = C.forward_velocity_mps[i], hd = C.altitude_rate_mps[i];
    document.getElementById('r1').textContent = fmt(vf === null ? null : vf / 0.3048 * 10, 5).replace(/(\d)$/, '.$1');
    document.getElementById('r2').textContent = fmt(hd === null ? null : hd / 0.3048 * 10, 5).replace(/(\d)$/, '.$1');
    document.getElementById('r3').textContent = fmt(y === null ? null : y / 0.3048, 5);
    document.getElementById('dskysi').textContent = 'SI: ' + (vf === null ? '-' : vf.toFixed(1)) + ' m/s, ' +
      (hd === null ? '-' : hd.toFixed(2)) + ' m/s, ' + (y === null ? '-' : y.toFixed(1)) + ' m; thrust ' + f.toFixed(1) + ' %';
    document.getElementById('phase').textContent = ph > 0 ? 'P' + ph + ': ' + label(ph) : 'P63: ' + label(ph);
    document.getElementById('phase').style.color = color(ph);
    document.getElementById('tlabel').textContent = 't = ' + (t === null ? '-' : t.toFixed(1)) + ' s';
    window.__frame = i;
  }
  slider.addEventListener('input', () => show(+slider.value));
  let timer = null;
  document.getElementById('play').addEventListener('click', function () {
    if (timer) { clearInterval(timer); timer = null; this.textContent = 'Play'; return; }
    this.textContent = 'Pause';
    timer = setInterval(() => { const i = +slider.value + 1; if (i >= n) { clearInterval(timer); timer = null; document.getElementById('play').textContent = 'Play'; return; }
      slider.value = String(i); show(i); }, 50);
  });
  window.__hovers = 0;
  for (const id of ['profile', 'series']) document.getElementById(id).on('plotly_hover', () => { window.__hovers += 1; });
  show(0);
  window.__ready = true;
})();
