// The web console in a real browser, on the real pipeline: kinema_launch launch/pipeline.yaml
// with the Unitree G1, the default model and the web node; headless Chromium (software WebGL)
// opens the page. Checked: the page loads with no console errors; the G1's scene and meshes
// arrive; a prompt typed and started is accepted and the robot's bodies move; the sim's rolling
// reports fill the plots; the web node killed mid-stream is restarted by the launcher and the
// page reconnects, says so and drives the pipeline again (a new start moves the robot); a stop
// ends the stream with a final verdict. The render
// rate is printed (bench/web_console_bench.mjs measures it), the screenshot is kept.
//
//   node tests/web/console_browser_test.mjs BUILD_DIR [ARTIFACT_DIR]
import assert from 'node:assert/strict';
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import net from 'node:net';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

import {
  hasWebGl2, isReconnectNoise, launchBrowser, measureFps, openConsole, screenshot, state,
  waitFor,
} from './browser.mjs';

const source = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
const build = path.resolve(process.argv[2] || path.join(source, 'build'));
const artifacts = path.resolve(process.argv[3] || path.join(build, 'test-artifacts'));

function step(text) {
  console.log(`[web test] ${text}`);
}

function sleep(ms) {
  return new Promise((resolve) => setTimeout(resolve, ms));
}

async function freePort() {
  return new Promise((resolve, reject) => {
    const server = net.createServer();
    server.once('error', reject);
    server.listen(0, '127.0.0.1', () => {
      const { port } = server.address();
      server.close(() => resolve(port));
    });
  });
}

// kinema_launch with the web node; its output is collected (and shown when the test fails).
function startPipeline(runDir, port) {
  const args = [
    path.join(source, 'launch/pipeline.yaml'),
    '--set', `run_dir=${runDir}`,
    '--set', `robot=${path.join(source, 'assets/robots/unitree_g1')}`,
    '--set', 'web=true', '--set', `web_port=${port}`,
    '--set', `report_dir=${path.join(runDir, 'reports')}`,
  ];
  const child = spawn(path.join(build, 'nodes/kinema_launch'), args,
    { stdio: ['ignore', 'pipe', 'pipe'], detached: true });
  const pipeline = { child, log: '', exited: null };
  for (const stream of [child.stdout, child.stderr]) {
    stream.on('data', (data) => { pipeline.log += data.toString(); });
  }
  child.on('exit', (code, signal) => { pipeline.exited = code ?? signal; });
  return pipeline;
}

async function waitForLog(pipeline, pattern, timeoutMs, from = 0) {
  const deadline = Date.now() + timeoutMs;
  for (;;) {
    const match = pipeline.log.slice(from).match(pattern);
    if (match) return match;
    if (pipeline.exited !== null) throw new Error(`kinema_launch exited (${pipeline.exited})`);
    if (Date.now() > deadline) throw new Error(`no ${pattern} in the pipeline's output`);
    await sleep(100);
  }
}

function distance(a, b) {
  return Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
}

async function stopPipeline(pipeline) {
  if (pipeline.exited !== null) return;
  process.kill(-pipeline.child.pid, 'SIGTERM');
  const deadline = Date.now() + 15000;
  while (pipeline.exited === null && Date.now() < deadline) await sleep(100);
  if (pipeline.exited === null) process.kill(-pipeline.child.pid, 'SIGKILL');
}

async function main() {
  const runDir = fs.mkdtempSync(path.join(os.tmpdir(), 'kinema_web_test_'));
  const port = await freePort();
  const pipeline = startPipeline(runDir, port);
  let browser = null;
  let failed = true;
  try {
    const [, url] = await waitForLog(pipeline, /serving (http:\/\/127\.0\.0\.1:\d+\/)/, 60000);
    step(`the console is at ${url}`);
    browser = await launchBrowser();
    const { page, messages } = await openConsole(browser, url);
    assert.ok(await hasWebGl2(page), 'the browser has no WebGL 2');

    const scene = await waitFor(page,
      'k => k.connected && k.sceneBodies > 0 && k.meshesReceived === k.sceneMeshes', 30000);
    step(`scene: ${scene.sceneBodies} bodies, ${scene.meshesReceived} meshes of robot `
      + `${scene.scene.robot}, hash matches: ${scene.scene.matches}`);
    assert.equal(scene.sceneMeshes, 35, 'the G1 has 35 meshes');
    await waitFor(page, "k => k.statuses.generation && k.statuses.generation.state === 'running'"
      + " && k.statuses.retarget && k.statuses.sim && k.statuses.web", 120000);
    const ready = await state(page);
    assert.equal(ready.scene.matches, true, 'the description is for the console\'s model');

    // A typed prompt starts a stream.
    await page.click('#prompt-stream', { clickCount: 3 });
    await page.type('#prompt-stream', 'browser');
    await page.type('#prompt-text', 'a person walks forward');
    await page.click('#prompt-start');
    const replied = await waitFor(page, 'k => k.replies.length >= 1', 20000);
    const reply = replied.replies[0];
    step(`reply: ${JSON.stringify(reply)}`);
    assert.equal(reply.accepted, true, `the start was refused: ${reply.reason}`);
    assert.equal(reply.stream, 'browser');

    // The robot's bodies move. (How far depends on the motion the node samples for the prompt,
    // with a seed of its own: the model's walks are not all alike.)
    await waitFor(page, "k => k.selectedStream === 'browser' && k.posesReceived > 60", 30000);
    const a = (await state(page)).lastRootPosition;
    await sleep(3000);
    const b = (await state(page)).lastRootPosition;
    step(`pelvis moved ${(distance(a, b) * 100).toFixed(1)} cm in 3 s`);
    assert.ok(distance(a, b) > 0.01, 'the robot does not move');

    // The plots fill from the sim's rolling reports.
    const plotted = await waitFor(page, 'k => k.plotPoints >= 8', 30000);
    step(`plots: ${plotted.plotPoints} points from ${plotted.reportsReceived} reports`);

    const fps = await measureFps(page, 5);
    const drawn = await state(page);
    step(`render: ${fps.toFixed(1)} fps, ${drawn.triangles} triangles (${drawn.detail} detail; `
      + `software renderer: ${drawn.softwareRenderer})`);
    fs.mkdirSync(artifacts, { recursive: true });
    await screenshot(page, path.join(artifacts, 'web_console.png'));
    fs.writeFileSync(path.join(artifacts, 'web_console.json'), JSON.stringify({
      render_fps: fps, triangles: drawn.triangles, detail: drawn.detail,
      poses_received: drawn.posesReceived, plot_points: drawn.plotPoints,
    }, null, 2));

    // The web node dies mid-stream: the launcher restarts it and the page reconnects.
    const [, pid] = (pipeline.log.match(/started web \(pid (\d+)\)/g) || []).pop()
      .match(/pid (\d+)/);
    const logMark = pipeline.log.length;
    step(`killing the web node (pid ${pid})`);
    process.kill(Number(pid), 'SIGKILL');
    await waitFor(page, 'k => !k.connected', 10000);
    await waitForLog(pipeline, /started web \(pid \d+\)/, 20000, logMark);
    const back = await waitFor(page, 'k => k.connected && k.reconnects >= 1', 30000);
    const banner = await page.$eval('#banner', (e) => e.textContent);
    step(`reconnected (${back.reconnects}); banner: "${banner.trim()}"`);
    assert.match(banner, /reconnected/i);
    await waitFor(page, `k => k.meshesReceived === k.sceneMeshes && k.posesReceived > ${
      back.posesReceived + 30}`, 30000);
    // The page drives the pipeline again: a new start (the first walk may have ended by now, and
    // the robot stands still then) moves the robot.
    await page.click('#prompt-text', { clickCount: 3 });
    await page.type('#prompt-text', 'a person walks forward');
    await page.click('#prompt-start');
    const restarted = await waitFor(page, 'k => k.replies.length >= 2', 20000);
    assert.equal(restarted.replies[1].accepted, true, restarted.replies[1].reason);
    await waitFor(page, `k => k.posesReceived > ${restarted.posesReceived + 60}`, 30000);
    const c = (await state(page)).lastRootPosition;
    await sleep(2000);
    const d = (await state(page)).lastRootPosition;
    step(`after the reconnection the pelvis moved ${(distance(c, d) * 100).toFixed(1)} cm in 2 s`);
    assert.ok(distance(c, d) > 0.01, 'the robot does not move after the reconnection');

    // Stop: the stream ends and the sim gives its final verdict.
    await page.click('#prompt-stop');
    const stopped = await waitFor(page, 'k => k.replies.length >= 3', 20000);
    assert.equal(stopped.replies[2].accepted, true, stopped.replies[2].reason);
    const verdict = await waitFor(page, "k => k.finalVerdicts && k.finalVerdicts.browser", 60000);
    step(`final verdict: ${verdict.finalVerdicts.browser}`);

    const errors = messages.filter((m) => !isReconnectNoise(m));
    assert.deepEqual(errors, [], 'the page logged console errors or warnings');
    failed = false;
    step('passed');
  } finally {
    if (browser) await browser.close();
    await stopPipeline(pipeline);
    if (failed) {
      console.log('--- the pipeline\'s output (last 60 lines):');
      console.log(pipeline.log.split('\n').slice(-60).join('\n'));
    }
    fs.rmSync(runDir, { recursive: true, force: true });
  }
}

main().then(() => process.exit(0), (error) => {
  console.error(`[web test] FAILED: ${error.stack || error}`);
  process.exit(1);
});
