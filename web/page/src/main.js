// Wires the page together: the connection's messages go to the stream store and the panels,
// and one animation-frame loop draws the shown stream. window.kinemaConsole mirrors the state
// for the browser tests.

import { Connection, socketUrl } from './connection.js';
import { StreamStore } from './streams.js';
import { RobotView } from './scene.js';
import { SkeletonView } from './skeleton.js';
import { PromptBox } from './prompt.js';
import { Timeline } from './timeline.js';
import { Plots, failedChecks } from './plots.js';
import { NodeTable, NoticeLog } from './nodes.js';
import { createHooks } from './hooks.js';

const AUTO = '\u0001auto';   // the stream selector's "automatic" entry (no stream id is this)
const RECONNECTED_SHOWN_MS = 2000;
const CAPTION_PERIOD_MS = 250;
const TIMELINE_PERIOD_MS = 200;   // the bars move 5 times a second: each move is a repaint
const SLOW_FPS = 20;        // "auto" detail: below this for SLOW_SECONDS, the reduced meshes
const SLOW_SECONDS = 3;
// On a software renderer the page draws at most at the robot's frame rate: faster only burns
// the CPU the pipeline on the same machine needs. (1 ms of slack for the animation frames'
// jitter.)
const SOFTWARE_FRAME_MS = 1000 / 30 - 1;

const $ = (id) => document.getElementById(id);

const hooks = createHooks();
const store = new StreamStore();
const view = new RobotView($('view-canvas'));
const skeleton = new SkeletonView(view.scene);
const timeline = new Timeline($('timeline-rows'), (id) => selectStream(id));
const plots = new Plots($('plot-list'), $('verdict-body'), $('verdict-stream'));
const nodes = new NodeTable($('nodes-table'));
const notices = new NoticeLog($('notice-log'));
hooks.notices = notices.notices;

let connection = null;
let shownStreamId = null;   // the stream whose poses are drawn
let shownPose = null;       // the pose last applied to the robot
let bannerTimer = 0;

// ---- stream selection

const streamSelect = $('stream-select');

function selectStream(id) {
  store.pin(id);
  streamSelect.value = id === null ? AUTO : id;
}

function refreshStreamOptions() {
  const chosen = store.pinned === null ? AUTO : store.pinned;
  const options = [[AUTO, `auto (${label(store.selected())})`]];
  const ids = [...store.streams.keys()].sort((a, b) =>
    store.streams.get(b).order - store.streams.get(a).order);
  for (const id of ids) options.push([id, label(id)]);
  if (store.pinned !== null && !store.streams.has(store.pinned)) {
    options.push([store.pinned, label(store.pinned)]);
  }
  streamSelect.textContent = '';
  for (const [value, text] of options) {
    const option = document.createElement('option');
    option.value = value;
    option.textContent = text;
    streamSelect.appendChild(option);
  }
  streamSelect.value = chosen;
}

function label(id) {
  return id === '' ? '(rest pose)' : id;
}

streamSelect.addEventListener('change', () => {
  store.pin(streamSelect.value === AUTO ? null : streamSelect.value);
});

// The shown stream changed (or was started anew): everything that shows one stream follows.
function showSelected() {
  const id = store.selected();
  const stream = store.streams.get(id) || null;
  shownStreamId = id;
  shownPose = null;
  hooks.selectedStream = id;
  timeline.setSelected(id);
  plots.show(stream);
  hooks.plotPoints = plots.points;
  refreshStreamOptions();
  if (stream && stream.pose) rememberRoot(stream.pose);
}

store.onChange = (what, stream) => {
  if (what === 'timeline') {
    timeline.touch(stream);
  } else if (what === 'streams') {
    if (stream) timeline.touch(stream);
    if (stream && stream.id === shownStreamId) showSelected();
    else refreshStreamOptions();
    hooks.streams = [...store.streams.keys()];
  } else if (what === 'selection') {
    if (store.selected() !== shownStreamId) showSelected();
    else refreshStreamOptions();
  }
};

// ---- view options

// Each option takes effect now too: a reload may bring back the box's state from before.
function bindCheckbox(id, apply) {
  const box = $(id);
  box.addEventListener('change', () => apply(box.checked));
  apply(box.checked);
}

bindCheckbox('opt-follow', (on) => { view.followRoot = on; });
bindCheckbox('opt-shadows', (on) => view.setShadows(on));
bindCheckbox('opt-collision', (on) => view.setCollisionVisible(on));
bindCheckbox('opt-skeleton', (on) => skeleton.setEnabled(on));

const offsetInput = $('opt-skeleton-offset');
function applySkeletonOffset() {
  const metres = parseFloat(offsetInput.value);
  if (Number.isFinite(metres)) skeleton.setOffset(metres);
}
offsetInput.addEventListener('input', applySkeletonOffset);
applySkeletonOffset();

// Mesh detail. "auto": the reduced meshes on a software renderer, else the full ones until
// the frame rate stays low (then reduced, for the rest of the page's life).
const detailSelect = $('opt-detail');
const softwareRenderer = view.isSoftwareRenderer();
let autoDetail = softwareRenderer ? 'reduced' : 'full';
let slowSeconds = 0;

function applyDetail() {
  const detail = detailSelect.value === 'auto' ? autoDetail : detailSelect.value;
  view.setDetail(detail);
  hooks.detail = detail;
}

// Once a second, from the render loop.
function watchFrameRate(fps) {
  const loaded = hooks.sceneMeshes > 0 && hooks.meshesReceived === hooks.sceneMeshes;
  if (detailSelect.value !== 'auto' || autoDetail === 'reduced' || !loaded) return;
  slowSeconds = fps < SLOW_FPS ? slowSeconds + 1 : 0;
  if (slowSeconds < SLOW_SECONDS) return;
  autoDetail = 'reduced';
  applyDetail();
  notices.add('info', `${fps} fps with the full meshes: showing reduced ones (view: detail)`);
}

detailSelect.addEventListener('change', applyDetail);
hooks.softwareRenderer = softwareRenderer;
applyDetail();

// ---- prompt

const prompt = new PromptBox({
  send: (message) => connection.send(message),
  isRunning: (id) => {
    const stream = store.streams.get(id);
    return stream !== undefined && stream.running;
  },
  onReply: (reply, command) => {
    if (!reply.accepted) return;
    if (command.action === 'start') store.started(command.stream);
    else if (command.action === 'stop') store.stopped(command.stream);
  },
});

// ---- connection state

function showBanner(text, kind, hideAfterMs) {
  const banner = $('banner');
  clearTimeout(bannerTimer);
  banner.textContent = text;
  banner.className = kind;
  banner.hidden = false;
  if (hideAfterMs) bannerTimer = setTimeout(() => { banner.hidden = true; }, hideAfterMs);
}

function setConnected(connected) {
  hooks.connected = connected;
  const chip = $('conn-state');
  chip.textContent = connected ? 'connected' : 'disconnected';
  chip.className = 'conn ' + (connected ? 'conn-up' : 'conn-down');
  prompt.setConnected(connected);
}

// A new connection: what the page knew is rebuilt from what the server sends now.
function resetForConnection() {
  store.clear();
  timeline.clear();
  nodes.clear();
  hooks.statuses = {};
  showSelected();
}

// ---- messages

// 'PASS', or 'FAIL: ' and the checks that failed it (advisory ones do not).
function verdictText(report) {
  if (report.passed) return 'PASS';
  const { failed } = failedChecks(report);
  return 'FAIL' + (failed.length > 0 ? ': ' + failed.join(', ') : '');
}

function rememberRoot(pose) {
  const o = 7 * view.rootBody;
  if (o + 2 >= pose.bodies.length) return;
  const root = hooks.lastRootPosition;
  root[0] = pose.bodies[o];
  root[1] = pose.bodies[o + 1];
  root[2] = pose.bodies[o + 2];
}

function onScene(scene) {
  view.build(scene);
  skeleton.build(scene.smpl ? scene.smpl.parents : []);
  shownPose = null;
  hooks.scene = { robot: scene.robot, model_hash: scene.model_hash, matches: scene.matches };
  hooks.sceneBodies = (scene.bodies || []).length;
  hooks.sceneMeshes = (scene.meshes || []).length;
  hooks.meshesReceived = 0;
  view.setDetail(hooks.detail);
  $('robot-name').textContent = scene.robot || '(unnamed robot)';
  const warning = $('model-warning');
  warning.hidden = scene.matches !== false;
  if (scene.matches === false) {
    warning.textContent = 'the robot description differs from the node\'s MJCF: the view may be'
      + ' wrong';
    notices.add('warn', `scene: model ${scene.model_hash} does not match the node's MJCF`);
  }
}

const textHandlers = {
  hello(message) {
    hooks.hello = message;
    resetForConnection();
    if (message.version !== 1) {
      notices.add('warn', `the server speaks protocol version ${message.version}, this page 1`);
    }
    prompt.setReadOnly(message.read_only === true);
    $('robot-name').textContent = message.robot || '';
  },
  scene: onScene,
  status(message) {
    hooks.statuses[message.node] = message;
    nodes.status(message);
  },
  report(message) {
    hooks.reportsReceived += 1;
    if (message.final) hooks.finalVerdicts[message.stream] = verdictText(message);
    const restarted = store.report(message);
    plots.report(store.get(message.stream), message, restarted);
    hooks.plotPoints = plots.points;
  },
  segment(message) {
    store.segment(message);
  },
  stream_end(message) {
    store.streamEnd(message);
  },
  gap(message) {
    hooks.gaps += 1;
    store.gap(message);
  },
  reply(message) {
    hooks.replies.push(message);
    prompt.reply(message);
  },
  notice(message) {
    notices.add(message.level, message.text);
  },
  error(message) {
    hooks.errors.push(message);
    if (!prompt.error(message)) notices.add('error', 'server: ' + (message.reason || 'error'));
  },
  pong(message) {
    hooks.pongs.push(message);
  },
};

const binaryHandlers = {
  1(pose) {   // robot_pose
    hooks.posesReceived += 1;
    const stream = store.robotPose(pose);
    if (stream.id === shownStreamId) rememberRoot(pose);
  },
  2(mesh) {   // mesh
    const problem = view.setMesh(mesh);
    if (problem) {
      notices.add('warn', `mesh ${mesh.index} not shown: ${problem}`);
      return;
    }
    hooks.meshesReceived += 1;
    hooks.meshTriangles = view.meshTriangles();
  },
  3(pose) {   // smpl_pose
    hooks.smplReceived += 1;
    store.smplPose(pose);
  },
};

connection = new Connection(socketUrl(), {
  open(isReconnect) {
    hooks.reconnects = connection.reconnects;
    setConnected(true);
    if (isReconnect) showBanner('reconnected', 'back', RECONNECTED_SHOWN_MS);
    else $('banner').hidden = true;
  },
  close() {
    setConnected(false);
    showBanner('connection lost - reconnecting...', 'lost', 0);
  },
  text(message) {
    hooks.messagesReceived += 1;
    const handler = textHandlers[message.type];
    if (handler) handler(message);   // types a newer bridge adds are ignored
  },
  binary(decoded) {
    hooks.messagesReceived += 1;
    binaryHandlers[decoded.kind](decoded);
  },
  problem(text) {
    hooks.decodeProblems += 1;
    notices.add('error', text);
  },
});

hooks.send = (message) => connection.send(message);
hooks.selectStream = (id) => selectStream(id === undefined ? null : id);

// ---- the render loop

const caption = $('view-caption');
const stats = $('view-stats');
let secondStart = performance.now();
let framesThisSecond = 0;
let lastCaption = 0;
let lastTimeline = 0;
let lastRender = 0;

function drawCaption(now) {
  if (now - lastCaption < CAPTION_PERIOD_MS) return;
  lastCaption = now;
  const stream = store.streams.get(shownStreamId);
  const pose = stream ? stream.pose : null;
  let text = '';
  if (pose) {
    text = `${label(shownStreamId)}: frame ${pose.frame}, IK residual `
      + `${(pose.residual * 1000).toFixed(1)} mm`;
  } else if (shownStreamId !== '') {
    text = `${label(shownStreamId)}: no robot frame yet`;
  }
  if (caption.textContent !== text) caption.textContent = text;
}

function frame(now) {
  requestAnimationFrame(frame);
  if (softwareRenderer && now - lastRender < SOFTWARE_FRAME_MS) return;
  lastRender = now;
  const stream = store.streams.get(shownStreamId);
  const pose = stream ? stream.pose : null;
  if (pose && pose !== shownPose) {
    view.applyPose(pose);
    shownPose = pose;
  }
  skeleton.show(stream ? stream.smpl : null);
  if (now - lastTimeline >= TIMELINE_PERIOD_MS) {
    lastTimeline = now;
    timeline.update();
  }
  view.render();
  drawCaption(now);

  hooks.framesRendered += 1;
  framesThisSecond += 1;
  if (now - secondStart >= 1000) {
    hooks.renderFps = framesThisSecond;
    hooks.triangles = view.triangles();
    stats.textContent = `${framesThisSecond} fps, `
      + `${(hooks.triangles / 1000).toFixed(0)}k triangles`;
    framesThisSecond = 0;
    secondStart = now;
    nodes.tick();
    hooks.meshTriangles = view.meshTriangles();
    watchFrameRate(hooks.renderFps);
  }
}

refreshStreamOptions();
showSelected();
setConnected(false);
connection.start();
requestAnimationFrame(frame);
