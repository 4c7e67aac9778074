// What the page knows of each stream: its newest robot and SMPL poses, segments, gaps, end and
// reports, and which stream is shown. The rest pose that follows each scene is stream "".

export const FPS = 30;
const MAX_REPORTS = 3600;   // an hour of 1 Hz rolling reports per stream

function newStream(id, order) {
  return {
    id,
    order,               // when the page first saw it (or saw it start again), for "auto"
    pose: null,          // newest decoded robot_pose
    smpl: null,          // newest decoded smpl_pose
    frame: -1,           // newest frame index seen (robot or SMPL)
    segments: [],        // {segment, first_frame, text}, by first_frame
    gaps: [],            // {topic, from_frame, to_frame}
    end: null,           // {frame, reason}
    reports: [],         // report messages, oldest first
    running: false,      // started (seen or accepted) and not ended or stopped
  };
}

export class StreamStore {
  constructor() {
    this.streams = new Map();
    this.counter = 0;
    this.pinned = null;        // the stream the person chose; null: automatic
    this.lastStarted = null;   // the stream this page last started (kept across reconnects)
    this.newestPosing = null;  // the stream that most recently began sending poses
    this.onChange = () => {};  // (what, stream): 'streams', 'timeline', 'report', 'selection'
  }

  // Forgets every stream (a new connection rebuilds them from what the server sends).
  clear() {
    this.streams.clear();
    this.newestPosing = null;
    this.onChange('streams', null);
    this.onChange('selection', null);
  }

  get(id) {
    let stream = this.streams.get(id);
    if (!stream) {
      stream = newStream(id, ++this.counter);
      this.streams.set(id, stream);
      this.onChange('streams', stream);
    }
    return stream;
  }

  // The stream that is shown: the person's choice, else the one this page last started, else
  // the one that most recently began sending poses, else the rest pose "".
  selected() {
    if (this.pinned !== null) return this.pinned;
    if (this.lastStarted !== null && this.streams.has(this.lastStarted)) return this.lastStarted;
    if (this.newestPosing !== null) return this.newestPosing;
    if (this.lastStarted !== null) return this.lastStarted;
    return '';
  }

  pin(id) {
    this.pinned = id;
    this.onChange('selection', null);
  }

  started(id) {
    this.lastStarted = id;
    let stream = this.get(id);
    if (stream.end !== null) stream = this.replace(id);
    stream.running = true;
    this.onChange('selection', null);
  }

  stopped(id) {
    const stream = this.streams.get(id);
    if (stream) stream.running = false;
  }

  // A stream id started anew: its old history is dropped.
  replace(id) {
    const fresh = newStream(id, ++this.counter);
    this.streams.set(id, fresh);
    this.onChange('streams', fresh);
    return fresh;
  }

  // The stream a frame belongs to: a frame older than the stream's end, or older than the
  // newest of its own topic, belongs to a new run of the same id.
  current(id, frame, newestOfTopic) {
    const stream = this.get(id);
    const ended = stream.end !== null && frame < stream.end.frame;
    const back = newestOfTopic !== null && frame < newestOfTopic.frame;
    return ended || back ? this.replace(id) : stream;
  }

  robotPose(pose) {
    const known = this.streams.get(pose.stream);
    const stream = this.current(pose.stream, pose.frame, known ? known.pose : null);
    const first = stream.pose === null;
    stream.pose = pose;
    this.sawFrame(stream, pose.frame);
    if (first && pose.stream !== '') {
      const before = this.selected();
      this.newestPosing = pose.stream;
      if (this.selected() !== before) this.onChange('selection', null);
    }
    return stream;
  }

  smplPose(pose) {
    const known = this.streams.get(pose.stream);
    const stream = this.current(pose.stream, pose.frame, known ? known.smpl : null);
    stream.smpl = pose;
    this.sawFrame(stream, pose.frame);
    return stream;
  }

  sawFrame(stream, frame) {
    if (stream.id !== '' && stream.end === null) stream.running = true;
    if (frame > stream.frame) stream.frame = frame;
    this.onChange('timeline', stream);
  }

  segment(message) {
    let stream = this.current(message.stream, message.first_frame, null);
    const same = stream.segments.find((s) => s.segment === message.segment
      && s.first_frame === message.first_frame);
    if (same) {   // sent again (a repeated message): nothing new
      if (message.text) same.text = message.text;
      this.onChange('timeline', stream);
      return;
    }
    // A first segment again: the id was started anew (its end was not seen).
    if (message.segment === 0 && stream.segments.length > 0) stream = this.replace(stream.id);
    const entry = {
      segment: message.segment,
      first_frame: message.first_frame,
      text: message.text || '',
    };
    const at = stream.segments.findIndex((s) => s.first_frame > entry.first_frame);
    if (at < 0) stream.segments.push(entry);
    else stream.segments.splice(at, 0, entry);
    if (stream.end === null && stream.id !== '') stream.running = true;
    this.onChange('timeline', stream);
  }

  gap(message) {
    const stream = this.get(message.stream);
    stream.gaps.push({
      topic: message.topic,
      from_frame: message.from_frame,
      to_frame: message.to_frame,
    });
    this.onChange('timeline', stream);
  }

  streamEnd(message) {
    const stream = this.get(message.stream);
    stream.end = { frame: message.frame, reason: message.reason || '' };
    stream.running = false;
    if (message.frame > stream.frame) stream.frame = message.frame;
    this.onChange('timeline', stream);
  }

  // Returns true when the report starts the stream's series again (its frames went back).
  report(message) {
    const stream = this.get(message.stream);
    const last = stream.reports[stream.reports.length - 1];
    const restarted = last !== undefined && message.frames < last.frames;
    if (restarted) stream.reports = [];
    stream.reports.push(message);
    if (stream.reports.length > MAX_REPORTS) stream.reports.shift();
    this.onChange('report', stream);
    return restarted;
  }
}
