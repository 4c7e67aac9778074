// The nodes' health: one table row per node from its newest `status`, and a small log of the
// `notice` messages (and of the page's own problems, which must not go to the console).

import { escapeHtml } from './html.js';

const MAIN_COUNTERS = ['received', 'published', 'dropped', 'decode_errors'];
const STALE_AGE_S = 2;      // a heartbeat this old (nodes beat at about 1 Hz) is shown as stale
const MAX_NOTICES = 200;

function duration(seconds) {
  if (typeof seconds !== 'number' || !Number.isFinite(seconds)) return '-';
  if (seconds < 60) return seconds.toFixed(0) + 's';
  if (seconds < 3600) return (seconds / 60).toFixed(1) + 'm';
  return (seconds / 3600).toFixed(1) + 'h';
}

function count(value) {
  if (value === undefined || value === null) return '-';
  return typeof value === 'number' && !Number.isInteger(value) ? value.toPrecision(4) : value;
}

// One <tbody> per node: a row of the main numbers, and a second one for the other counters
// and the errors when it has any.
export class NodeTable {
  constructor(table) {
    this.table = table;
    this.rows = new Map();   // node -> {element (its tbody), status, receivedAt}
  }

  clear() {
    for (const row of this.rows.values()) row.element.remove();
    this.rows.clear();
  }

  status(status) {
    const node = String(status.node);
    let row = this.rows.get(node);
    if (!row) {
      const element = document.createElement('tbody');
      element.dataset.node = node;
      // Nodes in name order.
      const after = [...this.rows.keys()].filter((n) => n > node).sort()[0];
      this.table.insertBefore(element, after ? this.rows.get(after).element : null);
      row = { element };
      this.rows.set(node, row);
    }
    row.status = status;
    row.receivedAt = performance.now();
    this.draw(node, row);
  }

  // Once a second: a node whose status stopped coming is stale even before the bridge says lost.
  tick() {
    for (const [node, row] of this.rows) this.mark(node, row);
  }

  mark(node, row) {
    const status = row.status;
    const lost = status.alive === false || status.state === 'lost';
    const silent = (performance.now() - row.receivedAt) / 1000;
    const stale = !lost && (silent > STALE_AGE_S || (status.age_s || 0) > STALE_AGE_S);
    row.element.classList.toggle('lost', lost);
    row.element.classList.toggle('stale', stale);
  }

  draw(node, row) {
    const status = row.status;
    const counters = status.counters || {};
    const cells = [
      `<td class="name">${escapeHtml(node)}</td>`,
      `<td class="state">${escapeHtml(status.state || '')}`
        + `${status.alive === false ? ' (not alive)' : ''}</td>`,
      `<td class="num">${duration(status.uptime_s)}</td>`,
      `<td class="num">${count(status.restarts)}</td>`,
    ];
    for (const name of MAIN_COUNTERS) cells.push(`<td class="num">${count(counters[name])}</td>`);
    const extras = Object.keys(counters).filter((name) => !MAIN_COUNTERS.includes(name)).sort()
      .map((name) => `${escapeHtml(name)} ${count(counters[name])}`);
    if (status.pid) extras.unshift(`pid ${escapeHtml(status.pid)}`);
    const errors = Object.entries(status.errors || {})
      .map(([kind, text]) => `<div class="warning">${escapeHtml(kind)}: ${escapeHtml(text)}</div>`);
    let html = `<tr>${cells.join('')}</tr>`;
    if (extras.length > 0 || errors.length > 0) {
      html += `<tr class="extra"><td colspan="${cells.length}">${extras.join(' · ')}`
        + `${errors.join('')}</td></tr>`;
    }
    row.element.innerHTML = html;
    row.element.title = `heartbeat ${typeof status.age_s === 'number'
      ? status.age_s.toFixed(1) + ' s' : '?'} old`;
    this.mark(node, row);
  }
}

export class NoticeLog {
  constructor(list) {
    this.list = list;
    this.notices = [];
  }

  add(level, text) {
    const entry = { level: ['info', 'warn', 'error'].includes(level) ? level : 'info', text };
    this.notices.push(entry);
    const item = document.createElement('li');
    item.className = entry.level;
    const time = new Date().toTimeString().slice(0, 8);
    item.innerHTML = `<span class="time">${time}</span>`;
    item.appendChild(document.createTextNode(String(text)));
    this.list.appendChild(item);
    while (this.list.childElementCount > MAX_NOTICES) this.list.firstElementChild.remove();
    if (this.notices.length > MAX_NOTICES) this.notices.shift();
    this.list.scrollTop = this.list.scrollHeight;
  }
}
