// The summary table (review first, sortable) and the rotation groups' table.

// ---- The summary table. ----
const keys = [
  {key: 'name', head: 'channel', text: true, value: (r) => r.name, show: (r) => r.name},
  {
    key: 'filter',
    head: 'filter',
    text: true,
    value: (r) => r.filter || '',
    show: (r) => r.filter || '-'
  },
];
(channels.length ? channels[0].chosen : []).forEach(([head], k) => {
  keys.push({
    key: 'chosen' + k,
    head,
    text: true,
    value: (r, ch) => ch ? ch.chosen[k][1] : '',
    show: (r, ch) => ch ? ch.chosen[k][1] : '-'
  });
});
const metric = (field, head, format) => ({
  key: field,
  head,
  value: (r) => num(r.metrics[field]),
  show: (r) => format(num(r.metrics[field]))
});
keys.push(
    metric('sm1_before', 'SM10', fixed2), metric('sm1_after', 'SM11', fixed2),
    metric('pct_sm1', '%SM1', fixed2), metric('sm2_before', 'SM20', fixed2),
    metric('sm2_after', 'SM21', fixed2), metric('pct_sm2', '%SM2', fixed2),
    metric('rms_deviation', 'RMS dev', general4), {
      key: 'max_abs_deviation',
      head: 'max dev',
      value: (r) => maxDeviation(r.metrics),
      show: (r) => 'max_abs_deviation' in r.metrics ? general4(maxDeviation(r.metrics)) : '-'
    },
    {
      key: 'gaps',
      head: 'gaps',
      text: true,
      value: (r, ch) => (r.gaps || []).length,
      show: (r, ch) => ch && ch.gapsText ? ch.gapsText : '-'
    },
    {
      key: 'needs_review',
      head: 'review',
      text: true,
      value: (r) => r.metrics.needs_review ? 1 : 0,
      show: (r) => r.metrics.needs_review ? 'REVIEW' : ''
    });
const table = document.getElementById('summary-table');
const headRow = document.createElement('tr');
keys.forEach((k) => {
  const th = document.createElement('th');
  th.textContent = k.head;
  th.dataset.sort = k.key;
  if (k.text) th.classList.add('text');
  th.addEventListener(
      'click',
      () => sortBy(
          k.key,
          sortKey === k.key ? -sortDirection : (k.text && k.key !== 'needs_review' ? 1 : -1)));
  headRow.appendChild(th);
});
table.tHead.appendChild(headRow);
const rows = results.map((r, i) => {
  const ch = byName.get(r.name);
  const tr = document.createElement('tr');
  tr.dataset.channel = r.name;
  tr.dataset.index = String(i);
  if (r.metrics.needs_review) tr.classList.add('review');
  if (!ch) tr.classList.add('no-plot');
  keys.forEach((k) => {
    const td = document.createElement('td');
    td.textContent = k.show(r, ch);
    td.dataset.key = k.key;
    const v = k.value(r, ch);
    td.dataset.value = String(v);
    if (k.text) td.classList.add('text');
    if (k.key === 'needs_review') td.classList.add('flag');
    tr.appendChild(td);
  });
  if (ch) tr.addEventListener('click', () => selectChannel(r.name));
  return {tr, r, ch};
});
let sortKey = null, sortDirection = -1;
// Review first, then the key (descending for numbers by default); ties keep the file's order.
function sortBy(key, direction) {
  sortKey = key;
  sortDirection = direction;
  const k = keys.find((x) => x.key === key);
  const sorted = rows.slice().sort((a, b) => {
    const review = (b.r.metrics.needs_review ? 1 : 0) - (a.r.metrics.needs_review ? 1 : 0);
    if (key !== 'needs_review' && review !== 0) return review;
    const va = k.value(a.r, a.ch), vb = k.value(b.r, b.ch);
    let c = typeof va === 'number' && typeof vb === 'number' ?
        (va === vb            ? 0 :
             Number.isNaN(va) ? 1 :
             Number.isNaN(vb) ? -1 :
             va < vb          ? -1 :
                                1) :
        String(va).localeCompare(String(vb), undefined, {numeric: true});
    if (c === 0) return Number(a.tr.dataset.index) - Number(b.tr.dataset.index);
    return c * direction;
  });
  const body = table.tBodies[0];
  sorted.forEach((row) => body.appendChild(row.tr));
  headRow.querySelectorAll('th').forEach((th) => {
    th.classList.toggle('sorted-asc', th.dataset.sort === key && direction > 0);
    th.classList.toggle('sorted-desc', th.dataset.sort === key && direction < 0);
  });
}
sortBy('pct_sm1', -1);
const reviewCount = summary.channels_needing_review ? Number(summary.channels_needing_review) : 0;
const rotationReviews = rotations.filter((g) => g.metrics && g.metrics.needs_review).length;
document.getElementById('summary-note').textContent = results.length + ' channels; ' + reviewCount +
    ' need review (%SM1 above the review threshold)' +
    (rotations.length ?
         '; ' + rotations.length + ' rotation groups, ' + rotationReviews + ' need review' :
         '') +
    '. Click a row to plot it; click a heading to sort (channels needing review stay first).';

if (rotations.length) {
  const box = document.getElementById('rotations');
  const title = document.createElement('h3');
  title.textContent =
      'Rotation groups, smoothed as rotations (geodesic angles, in each group\'s unit)';
  box.appendChild(title);
  const t = document.createElement('table');
  t.id = 'rotations-table';
  const head = document.createElement('tr');
  ['rotation', 'channels', 'SM10', 'SM11', '%SM1', 'SM20', 'SM21', '%SM2', 'RMS dev', 'max dev',
   'review']
      .forEach((x, i) => {
        const th = document.createElement('th');
        th.textContent = x;
        if (i < 2) th.classList.add('text');
        head.appendChild(th);
      });
  t.createTHead().appendChild(head);
  const body = t.createTBody();
  rotations.slice()
      .sort((a, b) => (b.metrics.needs_review ? 1 : 0) - (a.metrics.needs_review ? 1 : 0))
      .forEach((g) => {
        const tr = document.createElement('tr');
        tr.dataset.rotation = g.name;
        if (g.metrics.needs_review) tr.classList.add('review');
        const m = g.metrics;
        [[g.name, 'name'], [g.channels.join(','), 'channels'],
         [fixed2(num(m.sm1_before)), 'sm1_before'], [fixed2(num(m.sm1_after)), 'sm1_after'],
         [fixed2(num(m.pct_sm1)), 'pct_sm1'], [fixed2(num(m.sm2_before)), 'sm2_before'],
         [fixed2(num(m.sm2_after)), 'sm2_after'], [fixed2(num(m.pct_sm2)), 'pct_sm2'],
         [general4(num(m.rms_deviation)), 'rms_deviation'],
         ['max_abs_deviation' in m ? general4(maxDeviation(m)) : '-', 'max_abs_deviation'],
         [m.needs_review ? 'REVIEW' : '', 'needs_review']]
            .forEach(([text, key], i) => {
              const td = document.createElement('td');
              td.textContent = text;
              td.dataset.key = key;
              if (i < 2) td.classList.add('text');
              if (key === 'needs_review') td.classList.add('flag');
              tr.appendChild(td);
            });
        body.appendChild(tr);
      });
  box.appendChild(t);
}
