// The prompt box: a stream id, a sentence, Start / Append / Stop. Sends `command` messages and
// shows the `reply` to the last one (accepted or not, why, and the words the model did not
// understand).

import { escapeHtml } from './html.js';

// The sentence with each unknown word marked (case-insensitive, whole words).
function markWords(text, words) {
  const wanted = new Set(words.map((w) => String(w).toLowerCase()));
  return text.split(/(\s+|[.,;:!?]+)/).map((part) =>
    (wanted.has(part.toLowerCase()) ? `<mark>${escapeHtml(part)}</mark>` : escapeHtml(part)))
    .join('');
}

export class PromptBox {
  // send(message) -> bool; isRunning(stream) -> bool; onReply(reply, command it answers)
  constructor({ send, isRunning, onReply }) {
    this.send = send;
    this.isRunning = isRunning;
    this.onReply = onReply;
    this.nextId = 1;
    this.pending = new Map();   // id -> command sent
    this.lastId = 0;
    this.readOnly = false;
    this.connected = false;

    this.streamInput = document.getElementById('prompt-stream');
    this.textInput = document.getElementById('prompt-text');
    this.startButton = document.getElementById('prompt-start');
    this.appendButton = document.getElementById('prompt-append');
    this.stopButton = document.getElementById('prompt-stop');
    this.note = document.getElementById('prompt-note');
    this.replyBox = document.getElementById('prompt-reply');

    this.startButton.addEventListener('click', () => this.command('start'));
    this.appendButton.addEventListener('click', () => this.command('append'));
    this.stopButton.addEventListener('click', () => this.command('stop'));
    this.textInput.addEventListener('keydown', (event) => {
      if (event.key !== 'Enter' || event.isComposing) return;
      event.preventDefault();
      this.command(this.isRunning(this.stream()) ? 'append' : 'start');
    });
    this.updateControls();
  }

  stream() {
    return this.streamInput.value.trim();
  }

  setReadOnly(readOnly) {
    this.readOnly = readOnly;
    this.note.hidden = !readOnly;
    this.note.textContent = readOnly ? 'read-only: this console watches, it sends no commands' : '';
    this.updateControls();
  }

  setConnected(connected) {
    this.connected = connected;
    if (!connected && this.pending.size > 0) {
      // The replies to these will not come: the server forgets a closed connection's commands.
      if (this.pending.has(this.lastId)) {
        this.replyBox.innerHTML = '<span class="rejected">no reply</span>: the connection was lost';
      }
      this.pending.clear();
    }
    this.updateControls();
  }

  updateControls() {
    const disabled = this.readOnly || !this.connected;
    for (const element of [this.streamInput, this.textInput, this.startButton,
      this.appendButton, this.stopButton]) {
      element.disabled = disabled;
    }
  }

  command(action) {
    if (this.readOnly || !this.connected) return;
    const stream = this.stream();
    const text = this.textInput.value.trim();
    if (stream === '') {
      this.showLocal('a stream id is needed');
      return;
    }
    if (action !== 'stop' && text === '') {
      this.showLocal('type a sentence first');
      return;
    }
    const message = { type: 'command', id: this.nextId++, action, stream };
    if (action !== 'stop') message.text = text;
    if (!this.send(message)) {
      this.showLocal('not connected');
      return;
    }
    this.pending.set(message.id, message);
    this.lastId = message.id;
    this.replyBox.innerHTML = `<span class="pending">${escapeHtml(action)} "${escapeHtml(stream)}"`
      + ' sent, waiting for the reply...</span>';
  }

  showLocal(text) {
    this.replyBox.innerHTML = `<span class="rejected">${escapeHtml(text)}</span>`;
  }

  // A `reply`: returns the command it answers (undefined when it was not sent from here).
  reply(reply) {
    const command = this.pending.get(reply.id);
    this.pending.delete(reply.id);
    if (command) this.onReply(reply, command);
    if (reply.id !== this.lastId) return command;
    const what = command ? `${command.action} "${command.stream}": ` : '';
    const parts = [];
    parts.push(reply.accepted
      ? `<span class="accepted">${escapeHtml(what)}accepted</span>`
      : `<span class="rejected">${escapeHtml(what)}rejected</span>`);
    if (reply.reason) parts.push(' - ' + escapeHtml(reply.reason));
    const unknown = Array.isArray(reply.unknown_words) ? reply.unknown_words : [];
    if (unknown.length > 0) {
      const words = unknown.map((w) => `<mark>${escapeHtml(w)}</mark>`).join(' ');
      parts.push(`<div class="unknown">not understood: ${words}</div>`);
      if (command && command.text) {
        parts.push(`<div class="unknown muted">${markWords(command.text, unknown)}</div>`);
      }
    }
    this.replyBox.innerHTML = parts.join('');
    return command;
  }

  // An `error` answering one of our commands (a request the server could not read).
  error(message) {
    if (message.id === undefined || !this.pending.has(message.id)) return false;
    this.pending.delete(message.id);
    if (message.id === this.lastId) {
      this.showLocal('error: ' + (message.reason || 'the request could not be read'));
    }
    return true;
  }
}
