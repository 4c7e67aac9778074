#!/usr/bin/env python3
"""Soak test of the pipeline under faults: opt-in, not part of ctest (it takes an hour).

Runs launch/pipeline.yaml, starts, appends and stops streams at random and kills a random node
with SIGKILL now and then, for --duration seconds. Then checks:
  * no node crashed on its own (every exit the launcher reports is one of our kills);
  * every accepted stream ended exactly once downstream (one end-of-stream robot frame, one final
    sim report, unless it ended while the sim was down), and every frame of it is accounted for:
    validated by the sim, counted missing, or before the frame where a restarted sim joined it;
  * no leak: each node process that lived 12 minutes or more held at most 5 % more memory (RSS
    peak) in its last 5 minutes than in its first 5 after a 2-minute warm-up.
Prints a JSON summary; exit status 0 when every check holds, 1 otherwise. The run folder keeps
the launcher's log (launch.log), the sim's reports and rss.csv, every node's resident memory each
10 s (total and anonymous kB, with the number of streams active).

  python3 tests/faults/soak.py --build build [--duration 3600] [--kill-every 300] [--seed 1]

--launch runs another launch file with the same nodes and sockets, e.g. one that starts a node
under a memory profiler.
"""
import argparse
import json
import os
import random
import signal
import subprocess
import sys
import tempfile
import time

import msgpack
import zmq


def command(socket, stream, action, text="", seed=None):
    body = {"type": "motion_command", "v": 1, "stream": stream, "action": action}
    if text:
        body["text"] = text
    if seed is not None:
        body["seed"] = seed
    socket.send(msgpack.packb(body))
    if socket.poll(2000) == 0:
        return None
    return msgpack.unpackb(socket.recv(), raw=False)


def rss_kb(pid):
    """(resident kB, of it anonymous kB) of a process, or None when it is gone."""
    fields = {}
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                key, _, value = line.partition(":")
                if key in ("VmRSS", "RssAnon"):
                    fields[key] = int(value.split()[0])
    except OSError:
        return None
    if "VmRSS" not in fields:
        return None
    return fields["VmRSS"], fields.get("RssAnon", 0)


PROMPTS = ["a person walks forward", "a person turns left", "a person jumps", "a person waves",
           "a person squats", "a person stands still", "a person runs", "a person claps"]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--build", default="build", help="the build folder (its nodes/ programs)")
    parser.add_argument("--duration", type=float, default=3600, help="seconds of faults")
    parser.add_argument("--kill-every", type=float, default=300,
                        help="mean seconds between kills of a random node")
    parser.add_argument("--model", help="model.yaml (default: the shipped model)")
    parser.add_argument("--launch", help="launch file (default: the shipped launch/pipeline.yaml)")
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    rng = random.Random(args.seed)
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    bins = os.path.join(os.path.abspath(args.build), "nodes")
    run_dir = tempfile.mkdtemp(prefix="kinema_soak_")
    model = args.model or f"{root}/assets/models/default/model.yaml"
    log = open(f"{run_dir}/launch.log", "w")
    launch_file = args.launch or f"{root}/launch/pipeline.yaml"
    launcher = subprocess.Popen([f"{bins}/kinema_launch", launch_file,
                                 "--set", f"run_dir={run_dir}", "--set", f"model={model}",
                                 "--set", f"assets={root}/assets"],
                                stdout=log, stderr=subprocess.STDOUT)
    context = zmq.Context()
    frames = context.socket(zmq.SUB)
    frames.setsockopt(zmq.RCVHWM, 100000)
    frames.connect(f"ipc://{run_dir}/retarget.pub")
    frames.setsockopt(zmq.SUBSCRIBE, b"robot/frame")
    reports = context.socket(zmq.SUB)
    reports.connect(f"ipc://{run_dir}/sim.pub")
    for topic in (b"sim/report", b"sim/status"):
        reports.setsockopt(zmq.SUBSCRIBE, topic)
    statuses = context.socket(zmq.SUB)
    for node in ("generation", "retarget"):
        statuses.connect(f"ipc://{run_dir}/{node}.pub")
        statuses.setsockopt(zmq.SUBSCRIBE, f"{node}/status".encode())
    statuses.connect(f"ipc://{run_dir}/sim.pub")
    statuses.setsockopt(zmq.SUBSCRIBE, b"sim/status")

    def new_client():
        s = context.socket(zmq.REQ)
        s.setsockopt(zmq.LINGER, 0)
        s.connect(f"ipc://{run_dir}/generation.cmd")
        return s

    client = new_client()
    accepted = {}     # stream id -> start time
    active = set()
    ends = {}         # stream id -> end-of-stream robot frames seen
    last_frame = {}   # stream id -> last robot frame index
    finals = {}       # stream id -> final sim reports
    pids = {}         # node -> current pid (from its status)
    end_times = {}    # stream id -> when its end-of-stream robot frame came
    sim_down = []     # [kill time, time the next sim's status came] of each sim kill
    rss = {}          # pid -> [(t, kB)]
    node_of = {}      # pid -> node name
    rss_trace = open(f"{run_dir}/rss.csv", "w")  # t_s,node,pid,rss_kb,anon_kb,streams
    rss_trace.write("t_s,node,pid,rss_kb,anon_kb,streams\n")
    kills = 0
    next_kill = time.monotonic() + rng.expovariate(1 / args.kill_every)
    next_action = time.monotonic() + 5
    next_rss = time.monotonic()
    start = time.monotonic()
    counter = 0
    poller = zmq.Poller()
    for s in (frames, reports, statuses):
        poller.register(s, zmq.POLLIN)

    def take(timeout_ms):
        """Reads what the subscribers have, waiting up to timeout_ms for the first message."""
        for s, _ in poller.poll(timeout_ms):
            while True:
                try:
                    topic, body = s.recv_multipart(zmq.NOBLOCK)
                except zmq.Again:
                    break
                m = msgpack.unpackb(body, raw=False)
                if topic == b"robot/frame":
                    last_frame[m["stream"]] = m["frame"]
                    if m["eos"]:
                        ends[m["stream"]] = ends.get(m["stream"], 0) + 1
                        end_times[m["stream"]] = time.monotonic()
                        active.discard(m["stream"])
                elif topic == b"sim/report" and m["final"]:
                    finals.setdefault(m["stream"], []).append(m)
                elif topic.endswith(b"/status"):
                    if m["node"] == "sim" and sim_down and sim_down[-1][1] is None:
                        sim_down[-1][1] = time.monotonic()
                    pids[m["node"]] = m["pid"]
                    node_of[m["pid"]] = m["node"]

    while time.monotonic() - start < args.duration:
        take(50)
        now = time.monotonic()
        if now >= next_action:
            next_action = now + rng.uniform(0.5, 3.0)
            action = rng.choice(["start", "append", "stop"]) if active else "start"
            if action == "start" and len(active) < 3:
                counter += 1
                stream = f"soak-{counter}"
                reply = command(client, stream, "start", rng.choice(PROMPTS), rng.randrange(1000))
                if reply is None:
                    client.close()
                    client = new_client()  # the node is restarting: a new socket, no stuck REQ
                elif reply["accepted"]:
                    accepted[stream] = now
                    active.add(stream)
            elif action in ("append", "stop") and active:
                stream = rng.choice(sorted(active))
                reply = command(client, stream, action, rng.choice(PROMPTS))
                if reply is None:
                    client.close()
                    client = new_client()
        if now >= next_kill and pids:
            node = rng.choice(sorted(pids))
            try:
                os.kill(pids.pop(node), signal.SIGKILL)
                kills += 1
                if node == "sim":
                    sim_down.append([time.monotonic(), None])
            except ProcessLookupError:
                pass
            next_kill = now + rng.expovariate(1 / args.kill_every)
        if now >= next_rss:
            next_rss = now + 10
            for pid in set(pids.values()):
                kb = rss_kb(pid)
                if kb:
                    rss.setdefault(pid, []).append((now, kb[0]))
                    rss_trace.write(f"{now - start:.1f},{node_of[pid]},{pid},{kb[0]},{kb[1]},"
                                    f"{len(active)}\n")
            rss_trace.flush()
    for stream in sorted(active):
        command(client, stream, "stop")
    drain_until = time.monotonic() + 15
    while time.monotonic() < drain_until:
        take(100)
    launcher.send_signal(signal.SIGTERM)
    launcher.wait(60)
    log.close()
    rss_trace.close()
    launch_log = open(f"{run_dir}/launch.log").read()

    problems = []
    ended_unseen = 0
    crashes = launch_log.count("crashed") - kills
    if crashes > 0:
        problems.append(f"{crashes} node exits that were not our kills")
    for stream in accepted:
        if ends.get(stream, 0) != 1:
            problems.append(f"stream {stream}: {ends.get(stream, 0)} end-of-stream frames")
        got = finals.get(stream, [])
        ended = end_times.get(stream)
        if not got and ended is not None and any(
                down <= ended + 1.0 and (up is None or ended <= up + 1.0)
                for down, up in sim_down):
            ended_unseen += 1  # every frame it still had came while no sim was listening
            continue
        if len(got) != 1:
            problems.append(f"stream {stream}: {len(got)} final sim reports")
            continue
        metrics = got[0]["metrics"]
        covered = metrics["input_frames_accepted"] + metrics["input_frames_missing"]
        expected = last_frame.get(stream, 0) + 1 - metrics["input_first_frame"]
        covered += metrics.get("input_frames_rejected", 0)
        if covered != expected:
            problems.append(f"stream {stream}: {expected} frames from where the sim joined, "
                            f"{covered} validated, rejected or counted missing")
    # Memory: the most a process held in its last 5 minutes against the most it held in the 5
    # minutes after a 2-minute warm-up, for each process that lived 12 minutes or more. Peaks,
    # so that how many streams happened to be playing at one sample does not count.
    leaks = {}
    for pid, samples in rss.items():
        begin, end = samples[0][0], samples[-1][0]
        if end - begin < 720:
            continue
        first = max(kb for t, kb in samples if 120 <= t - begin < 420)
        last = max(kb for t, kb in samples if t >= end - 300)
        growth = last / first - 1
        leaks[f"{node_of[pid]} {pid}"] = round(growth * 100, 1)
        if growth > 0.05:
            problems.append(f"{node_of[pid]} pid {pid}: RSS peak grew {growth * 100:.1f} % "
                            f"({first} kB -> {last} kB)")
    summary = {"duration_s": args.duration, "streams": len(accepted), "kills": kills,
               "streams_ended_while_sim_down": ended_unseen,
               "rss_growth_percent": leaks, "problems": problems, "run_dir": run_dir}
    print(json.dumps(summary, indent=2))
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
