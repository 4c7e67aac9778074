#!/usr/bin/env python3
"""A Kinema client in pure Python: commands to the generation node, and any topic's messages.

Needs only Debian's python3-zmq and python3-msgpack. The wire format is msgs/README.md: a
command is one msgpack map {"type": "motion_command", "v": 1, "stream", "action", "text",
["seed"], ["max_duration"]} sent on a REQ socket, and its reply one "command_reply" map
{"accepted", "reason", "stream", ["unknown_words"]}; every published message is two frames,
[topic, msgpack map] with "type" and "v" (the schema's major version) in it.

As a module:

    from kinema_client import KinemaClient, subscribe
    with KinemaClient("ipc:///tmp/kinema/generation.cmd") as client:
        reply = client.start("a person waves", stream="demo", seed=3, max_duration=5)
        for topic, frame in subscribe("ipc:///tmp/kinema/retarget.pub", "robot/frame"):
            print(frame["stream"], frame["frame"], frame["q"][:3])
            if frame["eos"]:
                break
        client.stop(stream="demo")

From the command line (exit status 0 done, 1 rejected or no answer, 2 bad command line):

    kinema_client.py prompt TEXT [--command E] [--stream ID] [--seed N] [--max-duration S]
    kinema_client.py append TEXT [--command E] [--stream ID] [--max-duration S]
    kinema_client.py stop [--command E] [--stream ID]
    kinema_client.py echo TOPIC [-n N] [--endpoint E] [--timeout S]   # one JSON line each
"""

import argparse
import contextlib
import json
import logging
import math
import os
import re
import sys
import time

try:
    import msgpack
    import zmq
except ImportError as error:
    _MISSING = f"kinema_client.py needs Debian's python3-zmq and python3-msgpack ({error})"
    if __name__ == "__main__":
        sys.exit(_MISSING)  # a clear message instead of a traceback
    raise ImportError(_MISSING) from error

# The nodes' default endpoints (msgs/topics.h).
GENERATION_COMMAND_ENDPOINT = "ipc:///tmp/kinema/generation.cmd"
GENERATION_PUB_ENDPOINT = "ipc:///tmp/kinema/generation.pub"
RETARGET_PUB_ENDPOINT = "ipc:///tmp/kinema/retarget.pub"
SIM_PUB_ENDPOINT = "ipc:///tmp/kinema/sim.pub"

SCHEMA_VERSION = 1  # the newest "v" of every message type this client understands
MAX_MESSAGE_BYTES = 4 << 20  # ZeroMQ drops larger frames (as msgs::SubscriberOptions does)
# The wire's limits (msgs/README.md, "Limits"; msgs/limits.h).
MAX_STREAM_ID_BYTES = 64
MAX_PROMPT_BYTES = 1024
# The command socket drops the connection of a larger request without a reply.
MAX_REQUEST_FRAME_BYTES = 64 << 20
STREAM_ID = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]{0,%d}" % (MAX_STREAM_ID_BYTES - 1), re.ASCII)

_LOG = logging.getLogger("kinema_client")


class KinemaError(Exception):
    """Something a Kinema node said, or did not say, that the caller has to handle."""


class KinemaTimeout(KinemaError, TimeoutError):
    """No reply, or no message, within the time allowed."""


class KinemaDecodeError(KinemaError, ValueError):
    """Bytes that are not a message of the expected type and version."""


def _is_control(char):
    """C0, DEL and C1: not allowed in a prompt."""
    return ord(char) < 0x20 or 0x7F <= ord(char) <= 0x9F


def encode_motion_command(stream, action, text="", seed=None, max_duration=None):
    """One motion_command body, as msgs/motion_command.cc's Encode writes it.

    Keys in its order: type v stream action text [seed] [max_duration]; seed is an unsigned
    integer, max_duration a float32 (seconds of motion for this prompt, > 0).
    """
    if not isinstance(stream, str) or not STREAM_ID.fullmatch(stream):
        raise ValueError(f"stream: expected 1 to {MAX_STREAM_ID_BYTES} ASCII letters, digits, "
                         f"'_', '-' or '.', not starting with '.' or '-', found {stream!r:.80}")
    if action not in ("start", "append", "stop"):
        raise ValueError(f'action: expected "start", "append" or "stop", found {action!r}')
    if not isinstance(text, str) or len(text.encode("utf-8", "surrogatepass")) > MAX_PROMPT_BYTES:
        raise ValueError(f"text: expected a prompt of at most {MAX_PROMPT_BYTES} bytes, "
                         f"found {text!r:.80}")
    if any(_is_control(c) or 0xD800 <= ord(c) <= 0xDFFF for c in text):
        raise ValueError(f"text: control characters and lone surrogates are not allowed, "
                         f"found {text!r:.80}")
    if text and text.isspace():
        raise ValueError("text: expected a prompt, found only white space")
    command = {"type": "motion_command", "v": SCHEMA_VERSION, "stream": stream,
               "action": action, "text": text}
    if seed is not None:
        if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**64:
            raise ValueError(f"seed: expected an integer from 0 to 2^64 - 1, found {seed!r}")
        command["seed"] = seed
    if max_duration is not None:
        if not 0 < float(max_duration) < 3.4e38:  # a finite float32
            raise ValueError(f"max_duration: expected seconds > 0, found {max_duration!r}")
        command["max_duration"] = float(max_duration)
    return msgpack.packb(command, use_bin_type=True, use_single_float=True)


def decode_message(body, expected_type=None):
    """The message in `body` as a dict; raises KinemaDecodeError naming what is wrong.

    Checks the envelope only ("type" and "v", and `expected_type` if given); a "v" newer than
    SCHEMA_VERSION is rejected, naming both versions. Keys a newer schema adds are kept.
    """
    try:
        message = msgpack.unpackb(body, raw=False)
    except (ValueError, TypeError, msgpack.UnpackException) as error:
        raise KinemaDecodeError(f"message: not msgpack ({error})") from error
    if not isinstance(message, dict):
        raise KinemaDecodeError(f"message: expected a map, found {type(message).__name__}")
    kind, version = message.get("type"), message.get("v")
    if not isinstance(kind, str):
        raise KinemaDecodeError(f"message.type: expected a string, found {kind!r}")
    if isinstance(version, bool) or not isinstance(version, int) or version < 0:
        raise KinemaDecodeError(f"{kind}.v: expected an unsigned integer, found {version!r}")
    if version > SCHEMA_VERSION:
        raise KinemaDecodeError(f"{kind} is version {version}, but this client only supports "
                                f"up to version {SCHEMA_VERSION}")
    if expected_type is not None and kind != expected_type:
        raise KinemaDecodeError(f"message: expected a {expected_type}, found a {kind}")
    return message


def _check_reply(reply):
    """The command_reply dict, its fields checked (accepted bool, reason and stream str,
    unknown_words a list of str, [] when absent)."""
    for key, kind in (("accepted", bool), ("reason", str), ("stream", str)):
        if not isinstance(reply.get(key), kind):
            raise KinemaDecodeError(f"command_reply.{key}: expected a {kind.__name__}, "
                                    f"found {reply.get(key)!r}")
    words = reply.setdefault("unknown_words", [])
    if not isinstance(words, list) or not all(isinstance(w, str) for w in words):
        raise KinemaDecodeError(f"command_reply.unknown_words: expected a list of str, "
                                f"found {words!r}")
    return reply


class KinemaClient:
    """Sends motion commands to the generation node over a REQ socket (one request at a time).

    Each call returns the decoded command_reply as a dict ({"type", "v", "accepted", "reason",
    "stream", "unknown_words"}): a rejected command is a reply with accepted False and the node's reason. No
    reply within timeout_s raises KinemaTimeout; the REQ socket is then closed and a new one
    connected, so the next request goes out on a fresh socket and a late reply is dropped.
    Not thread-safe (ZeroMQ sockets are not); close() it, or use it in a `with` block.
    """

    def __init__(self, command_endpoint=GENERATION_COMMAND_ENDPOINT, timeout_s=5, context=None):
        if not timeout_s > 0:
            raise ValueError(f"timeout_s: expected seconds > 0, found {timeout_s!r}")
        self.command_endpoint = command_endpoint
        self.timeout_s = timeout_s
        self._own_context = context is None
        self._context = zmq.Context() if context is None else context
        self._socket = None
        self._connect()

    def start(self, text, stream="demo", seed=None, max_duration=None):
        """Starts (or replaces) stream `stream` with prompt `text`."""
        return self.request(encode_motion_command(stream, "start", text, seed, max_duration))

    def append(self, text, stream="demo", max_duration=None):
        """Appends a prompt that continues the stream's motion from where it is."""
        return self.request(encode_motion_command(stream, "append", text, None, max_duration))

    def stop(self, stream="demo"):
        """Ends the stream; its last frame carries eos."""
        return self.request(encode_motion_command(stream, "stop"))

    def request(self, body):
        """Sends one encoded motion_command and returns the decoded command_reply."""
        if len(body) > MAX_REQUEST_FRAME_BYTES:
            raise KinemaError(f"a request of {len(body)} bytes exceeds the transport's limit of "
                              f"{MAX_REQUEST_FRAME_BYTES} bytes (the node would drop the "
                              f"connection without a reply); nothing was sent")
        self._socket.send(body)
        if not self._socket.poll(math.ceil(self.timeout_s * 1000), zmq.POLLIN):
            self._connect()  # a REQ socket that awaits a reply could never send again
            raise KinemaTimeout(f"no reply from {self.command_endpoint} within "
                                f"{self.timeout_s:g} s (is kinema_generation running there?)")
        return _check_reply(decode_message(self._socket.recv(), "command_reply"))

    def close(self):
        if self._socket is not None:
            self._socket.close(linger=0)
            self._socket = None
        if self._own_context:
            self._context.term()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def _connect(self):
        if self._socket is not None:
            self._socket.close(linger=0)
        self._socket = self._context.socket(zmq.REQ)
        self._socket.setsockopt(zmq.LINGER, 0)
        try:
            self._socket.connect(self.command_endpoint)
        except zmq.ZMQError as error:
            self._socket.close(linger=0)
            self._socket = None
            raise KinemaError(f"cannot connect to {self.command_endpoint!r}: {error}") from error


def subscribe(endpoint, topic_prefix="", timeout_s=None, context=None):
    """Yields (topic, message dict) for every message whose topic starts with `topic_prefix`.

    `endpoint` is one endpoint or a list of them (a node's publishing endpoint). A message that
    does not decode is logged (logger "kinema_client") and skipped. With timeout_s, raises
    KinemaTimeout when no message arrives for that long; without, waits for ever. The first
    messages after connecting can be missed (ZeroMQ's slow joiner); a latched topic such as
    robot/description is sent to each new subscriber.
    """
    endpoints = [endpoint] if isinstance(endpoint, str) else list(endpoint)
    own_context = context is None
    context = zmq.Context() if context is None else context
    socket = context.socket(zmq.SUB)
    try:
        socket.setsockopt(zmq.LINGER, 0)
        socket.setsockopt(zmq.MAXMSGSIZE, MAX_MESSAGE_BYTES)
        socket.setsockopt(zmq.SUBSCRIBE, topic_prefix.encode())
        for e in endpoints:
            try:
                socket.connect(e)
            except zmq.ZMQError as error:
                raise KinemaError(f"cannot connect to {e!r}: {error}") from error
        while True:
            if timeout_s is not None and not socket.poll(math.ceil(timeout_s * 1000)):
                raise KinemaTimeout(f"no message on {topic_prefix or 'any topic'} from "
                                    f"{', '.join(endpoints)} for {timeout_s:g} s")
            frames = socket.recv_multipart()
            if len(frames) != 2:
                _LOG.warning("dropped a message of %d frames (expected 2: topic, body)",
                             len(frames))
                continue
            topic = frames[0].decode("utf-8", errors="replace")
            try:
                message = decode_message(frames[1])
            except KinemaDecodeError as error:
                _LOG.warning("%s: dropped a bad message (%d bytes): %s", topic, len(frames[1]),
                             error)
                continue
            yield topic, message
    finally:
        socket.close(linger=0)
        if own_context:
            context.term()


# ---- command line ----------------------------------------------------------------------------

_PROGRAM = "kinema_client.py"


def _default_endpoint(topic):
    """The publishing endpoint of the node that owns `topic` (msgs/README.md), or None."""
    node = topic.split("/", 1)[0]
    return {"motion": GENERATION_PUB_ENDPOINT, "generation": GENERATION_PUB_ENDPOINT,
            "robot": RETARGET_PUB_ENDPOINT, "retarget": RETARGET_PUB_ENDPOINT,
            "sim": SIM_PUB_ENDPOINT}.get(node)


def _positive(text):
    """An argparse type: a finite number > 0."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not 0 < value < math.inf:
        raise argparse.ArgumentTypeError(f"expected a number > 0, found {text!r}")
    return value


def _unsigned(text):
    """An argparse type: an integer >= 0."""
    if not (text.isascii() and text.isdigit()):
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, found {text!r}")
    return int(text)


def _parser():
    parser = argparse.ArgumentParser(prog=_PROGRAM, description="A Kinema client: send "
                                     "prompts to the generation node, print any topic.")
    commands = parser.add_subparsers(dest="command_name", required=True)
    for name, helptext in (("prompt", "start a stream with a prompt"),
                           ("append", "continue the stream's motion with a prompt"),
                           ("stop", "end the stream")):
        p = commands.add_parser(name, help=helptext)
        if name != "stop":
            p.add_argument("text", metavar="TEXT")
        p.add_argument("--command", default=GENERATION_COMMAND_ENDPOINT, metavar="E",
                       help="the generation node's command endpoint (default: %(default)s)")
        p.add_argument("--stream", default="demo", metavar="ID", help="stream id (demo)")
        p.add_argument("--timeout", type=_positive, default=5.0, metavar="S",
                       help="seconds to wait for the reply (5)")
        if name == "prompt":
            p.add_argument("--seed", type=_unsigned, metavar="N", help="sampling seed")
        if name != "stop":
            p.add_argument("--max-duration", type=_positive, metavar="S",
                           help="seconds of motion for this prompt")
    echo = commands.add_parser("echo", help="print a topic's messages, one JSON line each")
    echo.add_argument("topic", metavar="TOPIC", help="e.g. robot/frame")
    echo.add_argument("-n", type=int, default=-1, metavar="N", help="stop after N messages")
    echo.add_argument("--endpoint", metavar="E",
                      help="where the topic is published (default: its node's endpoint)")
    echo.add_argument("--timeout", type=_positive, metavar="S",
                      help="fail when no message arrives for S seconds")
    return parser


def _send(args):
    """prompt / append / stop: sends the command, prints the reply; returns the exit status."""
    what = {"prompt": "start", "append": "append", "stop": "stop"}[args.command_name]
    if what != "stop":
        what += f' "{args.text}"'
    what += f' on stream "{args.stream}"'
    with KinemaClient(args.command, timeout_s=args.timeout) as client:
        if args.command_name == "prompt":
            reply = client.start(args.text, args.stream, args.seed, args.max_duration)
        elif args.command_name == "append":
            reply = client.append(args.text, args.stream, args.max_duration)
        else:
            reply = client.stop(args.stream)
    if not reply["accepted"]:
        print(f"{_PROGRAM}: {what} rejected: {reply['reason'] or '(no reason given)'}",
              file=sys.stderr)
        return 1
    note = f" ({reply['reason']})" if reply["reason"] else ""
    print(f"{what}: accepted{note}", flush=True)
    if reply["unknown_words"]:
        print(f"{_PROGRAM}: warning: the model knows no meaning for: "
              f"{', '.join(reply['unknown_words'])}", file=sys.stderr)
    return 0


def _json_value(value):
    """What json.dumps cannot write itself: msgpack bin values, as hex."""
    if isinstance(value, (bytes, bytearray)):
        return value.hex()
    raise TypeError(f"cannot write {type(value).__name__} as JSON")


def _echo(args, parser):
    """echo: one JSON line per message on exactly TOPIC; returns the exit status."""
    endpoint = args.endpoint or _default_endpoint(args.topic)
    if endpoint is None:
        parser.error(f"no default endpoint for {args.topic}: give --endpoint")
    if args.n == 0:
        return 0
    printed = 0
    with contextlib.closing(subscribe(endpoint, args.topic, args.timeout)) as messages:
        for topic, message in messages:
            if topic != args.topic:
                continue  # a longer topic with the same prefix
            line = {"topic": topic, "receive_mono_ns": time.monotonic_ns(), "message": message}
            print(json.dumps(line, default=_json_value), flush=True)
            printed += 1
            if printed == args.n:
                break
    return 0


def main(argv=None):
    parser = _parser()
    args = parser.parse_args(argv)
    try:
        if args.command_name == "echo":
            return _echo(args, parser)
        return _send(args)
    except (KinemaError, ValueError) as error:
        print(f"{_PROGRAM}: {error}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 0
    except BrokenPipeError:  # e.g. piped into head: no traceback when Python flushes stdout
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


if __name__ == "__main__":
    sys.exit(main())
