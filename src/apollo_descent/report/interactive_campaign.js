// The campaign page of report/interactive.py: D holds the data (JSON), Plotly is inline.
(function () {
  const cfg = {responsive: true, displaylogo: false};
  Plotly.newPlot('landing', D.groups.map(g => ({x: g.x, y: g.y, text: g.text, name: g.name, mode: 'markers', type: 'scattergl',
    marker: {color: g.color, size: 5}, hovertemplate: '%{text}<extra></extra>'})).concat([{x: [0], y: [0], mode: 'markers',
    name: 'landing site', marker: {symbol: 'cross', size: 14, color: 'black'}}]),
    {title: {text: 'landing points relative to the site', font: {size: 13}}, hovermode: 'closest',
     xaxis: {title: {text: 'downrange [m] (+ = beyond the site)'}}, yaxis: {title: {text: 'crossrange [m]'}, scaleanchor: 'x'}}, cfg);
  Plotly.newPlot('sens', [{y: D.sens.names, x: D.sens.outcome, type: 'bar', orientation: 'h', name: 'with the outcome'},
    {y: D.sens.names, x: D.sens.miss, type: 'bar', orientation: 'h', name: 'with the miss distance'}],
    {title: {text: 'mutual information with the outcome and the miss [bits]', font: {size: 13}}, barmode: 'group',
     margin: {l: 330}, hovermode: 'closest'}, cfg);
  const names = Object.keys(D.hist);
  Plotly.newPlot('hist', names.map((k, i) => ({x: D.hist[k], type: 'histogram', name: k, xaxis: 'x' + (i ? i + 1 : ''),
    yaxis: 'y' + (i ? i + 1 : '')})), {grid: {rows: 1, columns: names.length, pattern: 'independent'}, showlegend: false,
    title: {text: 'touchdown statistics of the runs that came down', font: {size: 13}},
    annotations: names.map((k, i) => ({text: k, xref: 'x' + (i ? i + 1 : '') + ' domain', yref: 'paper', x: 0.5, y: -0.18, showarrow: false}))}, cfg);
  window.__hovers = 0;
  for (const id of ['landing', 'sens', 'hist']) document.getElementById(id).on('plotly_hover', () => { window.__hovers += 1; });
  window.__ready = true;
})();
