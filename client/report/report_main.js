// Start: the first channel of the table plotted, frame 1 shown; the page's state for scripts
// and tests (window.smoothdReport).

// ---- Start: the first channel of the table (review first, highest %SM1) is plotted. ----
const ordered =
    Array.from(table.tBodies[0].rows).map((tr) => tr.dataset.channel).filter((n) => byName.has(n));
channels.slice().sort((a, b) => ordered.indexOf(a.name) - ordered.indexOf(b.name)).forEach((ch) => {
  const option = document.createElement('option');
  option.value = ch.name;
  option.textContent = ch.name + (results[ch.result].metrics.needs_review ? '  (review)' : '');
  channelSelect.appendChild(option);
});
if (channels.length === 0) {
  document.getElementById('channel-info').textContent = 'No channel to plot.';
}
window.addEventListener('resize', () => {
  drawStage();
  drawPlots();
});
if (ordered.length) selectChannel(ordered[0]);
setFrame(0);

// For scripts and tests: the state the page shows.
window.smoothdReport = {
  meta,
  frame: () => frame,
  setFrame,
  playing: () => playing,
  range: () => range.slice(),
  setRange,
  selected: () => (selected ? selected.name : null),
  series: () => series,
  format: {fixed2, general4},
  screenPoints: () => drawnPoints.map((p) => p.slice()),
  pickNode,
  selectChannel,
  positions: (f, kind) => positions(f, kind || 'raw'),
  nodes: nodes.map((n) => n.name),
  reviewNodes: nodes.filter((n, i) => nodeReview[i]).map((n) => n.name),
  loadedMs: performance.now(),
};
