// Live plots of the sim's reports for the shown stream, each metric against its threshold (a
// dashed line), and the verdict of the newest report. x is the report's frames / 30: seconds
// of the stream.

import uPlot from 'uplot';
import { FPS } from './streams.js';
import { escapeHtml } from './html.js';

// The checks plotted, with the metric each judges when the report's `limits` do not say.
const PLOTS = [
  { check: 'foot_sliding', metric: 'foot_slide_mean_mps', title: 'foot sliding', unit: 'm/s' },
  { check: 'zmp', metric: 'dynamics_zmp_outside_fraction', title: 'ZMP outside', unit: '' },
  { check: 'joint_limits', metric: 'min_limit_margin_rad', title: 'limit margin', unit: 'rad',
    op: '>=' },
  { check: 'penetration', metric: 'max_penetration_m', title: 'penetration', unit: 'm' },
];
const PLOT_HEIGHT = 100;
const AXIS_STROKE = '#8a939d';
const GRID_STROKE = 'rgba(138, 147, 157, 0.15)';

function number(value) {
  if (value === null || value === undefined || !Number.isFinite(value)) return '-';
  if (value === 0) return '0';
  const magnitude = Math.abs(value);
  return magnitude >= 100 || magnitude < 0.001 ? value.toExponential(2) : value.toPrecision(3);
}

// An axis label: three significant digits, no trailing zeros ("-0.05", "0.125", "2e-4").
function tick(value) {
  if (value === 0) return '0';
  const magnitude = Math.abs(value);
  if (magnitude >= 1e4 || magnitude < 1e-3) return value.toExponential(0);
  return String(parseFloat(value.toPrecision(3)));
}

// A report's value for a plot: the metric its limits name (else the default), null when the
// report has none (a gap in the line).
function valueOf(report, spec) {
  const limit = report.limits && report.limits[spec.check];
  const metric = (limit && limit.metric) || spec.metric;
  const value = report.metrics ? report.metrics[metric] : undefined;
  return typeof value === 'number' && Number.isFinite(value) ? value : null;
}

function limitOf(report, spec) {
  const limit = report.limits && report.limits[spec.check];
  return limit && typeof limit.threshold === 'number' ? limit : null;
}

// The checks a report failed: {failed, advisory} (advisory ones are left out of the verdict).
export function failedChecks(report) {
  const limits = report.limits || {};
  const failed = [];
  const advisory = [];
  for (const [check, ok] of Object.entries(report.checks || {})) {
    if (ok !== false) continue;
    if (limits[check] && limits[check].advisory) advisory.push(check);
    else failed.push(check);
  }
  return { failed, advisory };
}

class Plot {
  constructor(container, spec) {
    this.spec = spec;
    this.element = document.createElement('div');
    this.element.className = 'plot';
    this.element.innerHTML = '<div class="plot-title"><span class="name"></span>'
      + '<span class="value"></span></div><div class="chart"></div>';
    this.element.querySelector('.name').textContent = spec.title;
    this.valueText = this.element.querySelector('.value');
    container.appendChild(this.element);
    this.data = [[], [], []];   // x (s), metric, threshold
    this.chart = new uPlot({
      width: Math.max(container.clientWidth, 200),
      height: PLOT_HEIGHT,
      legend: { show: false },
      cursor: { show: false },
      scales: { x: { time: false } },
      axes: [
        { stroke: AXIS_STROKE, grid: { stroke: GRID_STROKE }, ticks: { stroke: GRID_STROKE },
          size: 24 },
        { stroke: AXIS_STROKE, grid: { stroke: GRID_STROKE }, ticks: { stroke: GRID_STROKE },
          size: 50, values: (u, values) => values.map(tick) },
      ],
      series: [
        {},
        { label: spec.metric, stroke: '#4ea1ff', width: 1.5, spanGaps: false },
        { label: 'limit', stroke: '#e0524a', width: 1, dash: [6, 4], points: { show: false } },
      ],
    }, this.data, this.element.querySelector('.chart'));
  }

  resize(width) {
    this.chart.setSize({ width: Math.max(width, 200), height: PLOT_HEIGHT });
  }

  reset() {
    this.data = [[], [], []];
    this.chart.setData(this.data);
    this.valueText.textContent = '';
    this.valueText.classList.remove('failing');
  }

  // Adds a report's point (a report with the frames of the last replaces it: the final report
  // after the last rolling one). Does not redraw: redraw() does.
  add(report) {
    const x = report.frames / FPS;
    const value = valueOf(report, this.spec);
    const limit = limitOf(report, this.spec);
    const [xs, ys, ts] = this.data;
    const last = xs.length - 1;
    if (last >= 0 && xs[last] === x) {
      ys[last] = value;
      ts[last] = limit ? limit.threshold : null;
    } else {
      xs.push(x);
      ys.push(value);
      ts.push(limit ? limit.threshold : null);
    }
    const op = limit && limit.op ? limit.op : (this.spec.op || '<=');
    const unit = this.spec.unit ? ' ' + this.spec.unit : '';
    this.valueText.textContent = `${number(value)}${unit}`
      + (limit ? `  (limit ${op} ${number(limit.threshold)})` : '');
    const failing = report.checks && report.checks[this.spec.check] === false;
    this.valueText.classList.toggle('failing', failing);
  }

  redraw() {
    this.chart.setData(this.data);
  }
}

export class Plots {
  constructor(plotContainer, verdictBody, verdictStream) {
    this.container = plotContainer;
    this.verdictBody = verdictBody;
    this.verdictStream = verdictStream;
    this.plots = PLOTS.map((spec) => new Plot(plotContainer, spec));
    this.streamId = null;
    this.points = 0;   // points added to the plots, for the test hooks
    new ResizeObserver(() => {
      const width = this.container.clientWidth;
      for (const plot of this.plots) plot.resize(width);
    }).observe(this.container);
  }

  // Shows another stream (or the same stream's reports from the start again).
  show(stream) {
    this.streamId = stream ? stream.id : null;
    for (const plot of this.plots) plot.reset();
    if (!stream || stream.reports.length === 0) {
      this.verdict(null);
      return;
    }
    for (const report of stream.reports) {
      for (const plot of this.plots) plot.add(report);
    }
    for (const plot of this.plots) plot.redraw();
    this.verdict(stream.reports[stream.reports.length - 1]);
  }

  // A new report of a stream; returns the number of points it added to the shown plots.
  report(stream, report, restarted) {
    if (stream.id !== this.streamId) return 0;
    if (restarted) for (const plot of this.plots) plot.reset();
    for (const plot of this.plots) {
      plot.add(report);
      plot.redraw();
    }
    this.verdict(report);
    this.points += this.plots.length;
    return this.plots.length;
  }

  verdict(report) {
    this.verdictStream.textContent = this.streamId !== null && this.streamId !== ''
      ? `"${this.streamId}"` : '';
    if (!report) {
      this.verdictBody.innerHTML = '<span class="muted">no report yet</span>';
      return;
    }
    const passed = report.passed === true;
    const kind = report.final ? 'final' : 'rolling';
    const { failed, advisory } = failedChecks(report);
    const parts = [
      `<span class="badge ${passed ? 'pass' : 'fail'}">${passed ? 'PASS' : 'FAIL'}</span>`,
      `<span>${kind}, ${Number(report.frames)} frames `
        + `(${(Number(report.frames) / FPS).toFixed(1)} s)</span>`,
    ];
    if (report.end_reason) {
      parts.push(`<div class="muted">end: ${escapeHtml(report.end_reason)}</div>`);
    }
    if (failed.length > 0 || advisory.length > 0) {
      parts.push('<ul>');
      for (const check of failed) {
        parts.push(`<li class="failed">${this.describe(report, check)}</li>`);
      }
      for (const check of advisory) {
        parts.push(`<li class="advisory">${this.describe(report, check)} (advisory)</li>`);
      }
      parts.push('</ul>');
    }
    this.verdictBody.innerHTML = parts.join('');
  }

  // "penetration: max_penetration_m 0.031 (limit <= 0.02)"
  describe(report, check) {
    const limit = report.limits && report.limits[check];
    if (!limit || !limit.metric) return escapeHtml(check);
    const value = report.metrics ? report.metrics[limit.metric] : undefined;
    return `${escapeHtml(check)}: ${escapeHtml(limit.metric)} ${number(value)}`
      + (typeof limit.threshold === 'number'
        ? ` (limit ${escapeHtml(limit.op || '<=')} ${number(limit.threshold)})` : '');
  }
}
