// The size panel: raw against compressed bytes, the ratio, and the compressed bytes by part (as `loligo stats`).

const PART_COLORS = ['#8a93a3', '#4ea1ff', '#2a5f99', '#ffa043', '#99602a', '#5fd38d', '#377f55', '#c678dd'];
const bytes = n => `${Math.round(n).toLocaleString('en')} B`;

function el(tag, props = {}, ...children) {
  const node = Object.assign(document.createElement(tag), props);
  node.append(...children);
  return node;
}

function bar(parts, total) {
  const node = el('div', { className: 'bar' });
  for (const [share, color, title] of parts) {
    node.append(el('span', { title, style: `width:${(100 * share) / total}%;background:${color}` }));
  }
  return node;
}

export function showSizes(meta) {
  const body = document.getElementById('size-body');
  const raw = 40 * meta.parents.length * meta.samples;
  const size = meta.size;
  if (!size) {
    body.replaceChildren(
      el('div', { className: 'size-row' }, el('span', { textContent: 'raw' }), el('span', { textContent: bytes(raw) })),
      bar([[1, '#4ea1ff', 'raw']], 1),
      el('p', { textContent: 'Nothing compressed: run with --error 0.01cm or --compare FILE.lanim.' }),
    );
    return;
  }
  const rows = [
    el('div', { className: 'size-row' }, el('span', { textContent: 'raw (10 floats per bone and sample)' }),
      el('span', { textContent: bytes(size.raw_bytes) })),
    bar([[1, '#4ea1ff', 'raw']], 1),
    el('div', { className: 'size-row' }, el('span', { textContent: `compressed (${size.profile})` }),
      el('span', { textContent: bytes(size.compressed_bytes) })),
    bar([[size.compressed_bytes, '#ffa043', 'compressed']], size.raw_bytes),
    el('div', { className: 'size-row', id: 'ratio' }, el('b', { textContent: `ratio ${size.ratio.toFixed(2)} : 1` }),
      el('span', { textContent: `file with names ${bytes(size.file_bytes)}` })),
    el('h2', { textContent: 'compressed bytes by part', style: 'margin-top:10px' }),
    bar(size.parts.map((p, i) => [p.bytes, PART_COLORS[i % PART_COLORS.length], p.part]), size.compressed_bytes),
  ];
  const table = el('table', { className: 'parts' });
  size.parts.forEach((p, i) => {
    table.append(el('tr', {},
      el('td', {}, el('span', { className: 'swatch', style: `background:${PART_COLORS[i % PART_COLORS.length]}` })),
      el('td', { textContent: p.part }),
      el('td', { textContent: bytes(p.bytes) }),
      el('td', { textContent: `${((100 * p.bytes) / size.compressed_bytes).toFixed(1)}%` })));
  });
  table.append(el('tr', {}, el('td'), el('td', { textContent: 'names and bind pose (not counted)' }),
    el('td', { textContent: bytes(size.names_bytes) }), el('td')));
  body.replaceChildren(...rows, table);
}
