// The timeline: one horizontal bar per stream, frames at 30 fps from the left, with its
// segments (each prompt's text), lost frames as red gaps, the current frame and the end.

import { FPS } from './streams.js';

const SPAN_STEP = 10 * FPS;   // the bars' scale grows in steps of 10 s, so they rarely re-layout
// A segment whose prompt did not come through this console: the generation node's idle prompt
// (after a prompt's motion ended) or another client's.
const OTHER_CLIENT = '(idle, or another client\'s prompt)';

function percent(frame, span) {
  return (100 * frame / span).toFixed(3) + '%';
}

function seconds(frame) {
  return (frame / FPS).toFixed(1) + ' s';
}

export class Timeline {
  // onSelect(streamId): a bar was clicked.
  constructor(container, onSelect) {
    this.container = container;
    this.onSelect = onSelect;
    this.rows = new Map();   // stream id -> row state
    this.dirty = new Set();
    this.selected = null;
  }

  clear() {
    this.rows.clear();
    this.dirty.clear();
    this.container.innerHTML = '<p class="muted">no streams yet</p>';
  }

  // Something of the stream changed; the row is redrawn on the next update().
  touch(stream) {
    if (stream.id === '') return;   // the rest pose is not a stream anyone runs
    this.dirty.add(stream);
  }

  setSelected(id) {
    if (id === this.selected) return;
    this.selected = id;
    for (const [rowId, row] of this.rows) row.element.classList.toggle('selected', rowId === id);
  }

  // Called once per animation frame: redraws what changed since the last call.
  update() {
    if (this.dirty.size === 0) return;
    for (const stream of this.dirty) this.draw(stream);
    this.dirty.clear();
  }

  row(stream) {
    let row = this.rows.get(stream.id);
    if (row && row.stream === stream) return row;
    if (row) {
      row.element.remove();   // the id was started anew: a fresh row
    } else if (this.rows.size === 0) {
      this.container.innerHTML = '';
    }
    const element = document.createElement('div');
    element.className = 'tl-row';
    element.dataset.stream = stream.id;
    element.innerHTML = '<div class="tl-head"><span class="tl-id"></span><span class="tl-frame">'
      + '</span><span class="tl-info muted"></span><span class="tl-end"></span></div>'
      + '<div class="tl-bar"></div>';
    element.querySelector('.tl-id').textContent = stream.id;
    element.addEventListener('click', () => this.onSelect(stream.id));
    element.classList.toggle('selected', stream.id === this.selected);
    // Newest streams on top.
    this.container.prepend(element);
    row = {
      stream,
      element,
      frameText: element.querySelector('.tl-frame'),
      infoText: element.querySelector('.tl-info'),
      endText: element.querySelector('.tl-end'),
      bar: element.querySelector('.tl-bar'),
      layout: '',
      lastSegment: null,
      cursor: null,
    };
    this.rows.set(stream.id, row);
    return row;
  }

  draw(stream) {
    const row = this.row(stream);
    const current = Math.max(stream.frame, 0);
    let needed = current + 1;
    if (stream.end) needed = Math.max(needed, stream.end.frame + 1);
    for (const gap of stream.gaps) needed = Math.max(needed, gap.to_frame + 1);
    for (const segment of stream.segments) needed = Math.max(needed, segment.first_frame + 1);
    const span = Math.ceil(needed / SPAN_STEP) * SPAN_STEP;

    // Rebuild the bar's blocks only when they or the scale changed.
    const layout = [span, stream.segments.length, stream.gaps.length,
      stream.end ? stream.end.frame : -1].join(':');
    if (layout !== row.layout) {
      row.layout = layout;
      this.layoutBar(row, stream, span);
    }
    // The last segment runs up to the current frame (or the end): it grows every frame.
    if (row.lastSegment) {
      const last = stream.segments[stream.segments.length - 1];
      const until = stream.end ? stream.end.frame + 1 : current + 1;
      row.lastSegment.style.width = percent(Math.max(until - last.first_frame, 0), span);
    }
    row.cursor.style.left = percent(current, span);

    row.frameText.textContent = stream.frame >= 0
      ? `frame ${stream.frame} (${seconds(stream.frame)})` : 'no frame yet';
    const lost = stream.gaps.reduce((n, g) => n + (g.to_frame - g.from_frame + 1), 0);
    row.infoText.textContent = `${stream.segments.length} segment`
      + (stream.segments.length === 1 ? '' : 's') + (lost > 0 ? `, ${lost} frames lost` : '');
    row.endText.textContent = stream.end
      ? `ended at ${stream.end.frame}` + (stream.end.reason ? `: ${stream.end.reason}` : '') : '';
  }

  layoutBar(row, stream, span) {
    const bar = row.bar;
    bar.textContent = '';
    row.lastSegment = null;
    const segments = stream.segments;
    for (let i = 0; i < segments.length; ++i) {
      const segment = segments[i];
      const block = document.createElement('div');
      block.className = 'tl-seg';
      const text = segment.text !== '' ? segment.text : OTHER_CLIENT;
      if (segment.text === '') block.classList.add('other');
      block.textContent = text;
      block.title = `segment ${segment.segment} from frame ${segment.first_frame} `
        + `(${seconds(segment.first_frame)}): ${text}`;
      block.style.left = percent(segment.first_frame, span);
      if (i + 1 < segments.length) {
        block.style.width = percent(segments[i + 1].first_frame - segment.first_frame, span);
      } else {
        row.lastSegment = block;
      }
      bar.appendChild(block);
    }
    for (const gap of stream.gaps) {
      const block = document.createElement('div');
      block.className = 'tl-gap';
      block.title = `${gap.topic}: frames ${gap.from_frame}-${gap.to_frame} lost`;
      block.style.left = percent(gap.from_frame, span);
      block.style.width = percent(gap.to_frame - gap.from_frame + 1, span);
      bar.appendChild(block);
    }
    if (stream.end) {
      const mark = document.createElement('div');
      mark.className = 'tl-endmark';
      mark.title = `end at frame ${stream.end.frame}` + (stream.end.reason
        ? `: ${stream.end.reason}` : '');
      mark.style.left = percent(stream.end.frame, span);
      bar.appendChild(mark);
    }
    row.cursor = document.createElement('div');
    row.cursor.className = 'tl-cursor';
    bar.appendChild(row.cursor);
  }
}
