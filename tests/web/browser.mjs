// Helpers for the web console's browser tests: headless Chromium with software WebGL, the
// console page with its console messages collected, and polling of window.kinemaConsole.
//
//   import { launchBrowser, openConsole, waitFor } from './browser.mjs';
//   const browser = await launchBrowser();
//   const { page, messages } = await openConsole(browser, 'http://127.0.0.1:8470/');
//   await waitFor(page, 'k => k.connected && k.meshesReceived === k.sceneMeshes', 20000);
//
// puppeteer-core comes from web/page/node_modules (web/page/package-lock.json), so the tests
// run with `node tests/web/NAME.mjs` from anywhere, with nothing installed here.

import fs from 'node:fs';
import path from 'node:path';
import { createRequire } from 'node:module';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
export const pageDir = path.resolve(here, '../../web/page');
const require = createRequire(path.join(pageDir, 'package.json'));
const puppeteer = require('puppeteer-core');

// Software WebGL (SwiftShader through ANGLE): checked with Chromium 156 headless. Without
// --enable-unsafe-swiftshader Chromium still falls back to it but logs a deprecation warning
// into every page's console.
export const CHROMIUM_ARGS = [
  '--no-sandbox',
  '--use-gl=angle',
  '--use-angle=swiftshader',
  '--enable-unsafe-swiftshader',
  '--ignore-gpu-blocklist',
  '--window-size=1280,800',
];

export async function launchBrowser(options = {}) {
  const executablePath = process.env.CHROMIUM || '/usr/bin/chromium';
  if (!fs.existsSync(executablePath)) {
    throw new Error(`no Chromium at ${executablePath} (set CHROMIUM)`);
  }
  return puppeteer.launch({
    executablePath,
    headless: true,
    args: CHROMIUM_ARGS,
    defaultViewport: { width: 1280, height: 800 },
    ...options,
  });
}

// Chromium's own lines about a WebSocket that could not connect: expected while a test has
// the server down (the page retries); any other console error is the page's fault.
export function isReconnectNoise(message) {
  return /WebSocket connection to .* failed/.test(message.text);
}

// Opens the console page. `messages` collects, in order, every console message of type error
// or warning and every uncaught page error: {type: 'error' | 'warning' | 'pageerror', text,
// url}. A test normally ends with expect(messages).toEqual([]).
export async function openConsole(browser, url, { timeoutMs = 30000 } = {}) {
  const page = await browser.newPage();
  const messages = [];
  page.on('console', (message) => {
    const type = message.type();
    if (type !== 'error' && type !== 'warn' && type !== 'warning') return;
    const location = message.location();
    messages.push({
      type: type === 'warn' ? 'warning' : type,
      text: message.text(),
      url: location && location.url ? location.url : '',
    });
  });
  page.on('pageerror', (error) => {
    messages.push({ type: 'pageerror', text: String(error && error.stack || error), url: '' });
  });
  page.on('requestfailed', (request) => {
    // A WebSocket failure is reported by the console line above; this catches the page's files.
    if (request.resourceType() === 'websocket') return;
    messages.push({
      type: 'error',
      text: `request failed: ${request.url()} (${request.failure()?.errorText})`,
      url: request.url(),
    });
  });
  await page.goto(url, { waitUntil: 'load', timeout: timeoutMs });
  try {
    await page.waitForFunction(() => window.kinemaConsole !== undefined, { timeout: timeoutMs });
  } catch (error) {
    // The page's scripts did not run: what the console said is the reason.
    throw new Error(`${url}: no window.kinemaConsole after ${timeoutMs} ms; console: `
      + JSON.stringify(messages));
  }
  return { page, messages };
}

// Waits until predicateSource, a function's source taking window.kinemaConsole (e.g.
// 'k => k.posesReceived > 10'), is true in the page; resolves to window.kinemaConsole's
// serializable state then. Fails with that state in the message after timeoutMs.
export async function waitFor(page, predicateSource, timeoutMs = 10000, pollMs = 100) {
  const deadline = Date.now() + timeoutMs;
  for (;;) {
    const result = await page.evaluate((source) => {
      const k = window.kinemaConsole;
      // eslint-disable-next-line no-new-func
      const predicate = new Function('return (' + source + ');')();
      return { ok: Boolean(k && predicate(k)) };
    }, predicateSource);
    if (result.ok) return state(page);
    if (Date.now() >= deadline) {
      const now = await state(page);
      throw new Error(`timed out after ${timeoutMs} ms waiting for ${predicateSource}; state: `
        + JSON.stringify(summary(now)));
    }
    await new Promise((resolve) => setTimeout(resolve, pollMs));
  }
}

// window.kinemaConsole without its functions (what evaluate can return).
export async function state(page) {
  return page.evaluate(() => JSON.parse(JSON.stringify(window.kinemaConsole)));
}

function summary(k) {
  const { replies, notices, statuses, errors, pongs, ...rest } = k;
  return { ...rest, replies: replies.length, lastReply: replies[replies.length - 1],
    notices: notices.slice(-5), nodes: Object.keys(statuses) };
}

// Frames the page rendered per second over `seconds`, from its own frame counter.
export async function measureFps(page, seconds = 5) {
  const start = await page.evaluate(() => [window.kinemaConsole.framesRendered,
    performance.now()]);
  await new Promise((resolve) => setTimeout(resolve, seconds * 1000));
  const end = await page.evaluate(() => [window.kinemaConsole.framesRendered,
    performance.now()]);
  return (end[0] - start[0]) / ((end[1] - start[1]) / 1000);
}

// Sends a JSON message through the page's own connection; false when it is not connected.
export async function send(page, message) {
  return page.evaluate((m) => window.kinemaConsole.send(m), message);
}

export async function screenshot(page, file) {
  fs.mkdirSync(path.dirname(path.resolve(file)), { recursive: true });
  await page.screenshot({ path: file });
  return file;
}

// True when the page's browser has WebGL 2 (software or not).
export async function hasWebGl2(page) {
  return page.evaluate(() => document.createElement('canvas').getContext('webgl2') !== null);
}
