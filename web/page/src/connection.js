// The one WebSocket to kinema_web: connects, decodes, and reconnects with a backoff when the
// connection is lost. Text messages are JSON objects dispatched by their `type`; binary ones
// are decoded by protocol.js and dispatched by their kind.

import { decodeBinary, DecodeError } from './protocol.js';

const FIRST_RETRY_MS = 500;
const MAX_RETRY_MS = 5000;

// The WebSocket URL of the page's own origin. The query string is passed on unchanged: it
// carries `?token=` when the page was opened with one.
export function socketUrl() {
  const scheme = location.protocol === 'https:' ? 'wss' : 'ws';
  return scheme + '://' + location.host + '/ws' + location.search;
}

export class Connection {
  // handlers: {
  //   open(isReconnect), close(), text(message), binary(decoded), problem(text)
  // }
  constructor(url, handlers) {
    this.url = url;
    this.handlers = handlers;
    this.socket = null;
    this.connected = false;
    this.everConnected = false;
    this.reconnects = 0;   // successful connections after the first
    this.retryMs = FIRST_RETRY_MS;   // the wait before the next attempt
  }

  start() {
    this.open();
  }

  // Sends one JSON message; false when not connected (the caller tells the person).
  send(message) {
    if (!this.connected) return false;
    this.socket.send(JSON.stringify(message));
    return true;
  }

  open() {
    const socket = new WebSocket(this.url);
    socket.binaryType = 'arraybuffer';
    this.socket = socket;
    socket.onopen = () => this.onOpen(socket);
    socket.onmessage = (event) => this.onMessage(event);
    socket.onclose = () => this.onClose(socket);
    // An error is always followed by close, which handles it; nothing to do here.
    socket.onerror = () => {};
  }

  onOpen(socket) {
    if (socket !== this.socket) return;
    const isReconnect = this.everConnected;
    if (isReconnect) this.reconnects += 1;
    this.everConnected = true;
    this.connected = true;
    this.handlers.open(isReconnect);
  }

  onClose(socket) {
    if (socket !== this.socket) return;
    const wasConnected = this.connected;
    this.connected = false;
    this.socket = null;
    if (wasConnected || !this.everConnected) this.handlers.close();
    // Retry after the current delay, doubling it up to the maximum for the next failure.
    setTimeout(() => this.open(), this.retryMs);
    this.retryMs = Math.min(2 * this.retryMs, MAX_RETRY_MS);
  }

  onMessage(event) {
    // The server talks to us: the next loss starts the backoff anew. (Not on open: a server
    // that accepts and at once closes, e.g. with too many pages, is not retried twice a second.)
    this.retryMs = FIRST_RETRY_MS;
    if (typeof event.data === 'string') {
      let message;
      try {
        message = JSON.parse(event.data);
      } catch (e) {
        this.handlers.problem('a text message that is not JSON: ' + e.message);
        return;
      }
      if (message === null || typeof message !== 'object' || typeof message.type !== 'string') {
        this.handlers.problem('a text message without a type');
        return;
      }
      this.handlers.text(message);
      return;
    }
    let decoded;
    try {
      decoded = decodeBinary(event.data);
    } catch (e) {
      if (!(e instanceof DecodeError)) throw e;
      this.handlers.problem('a binary message that does not decode: ' + e.message);
      return;
    }
    if (decoded) this.handlers.binary(decoded);
  }
}
