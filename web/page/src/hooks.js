// window.kinemaConsole: a plain object mirroring what the page received and drew, read by the
// browser tests (tests/web/browser.mjs). The page only writes it; send() and selectStream()
// are the two ways in.

export function createHooks() {
  const hooks = {
    connected: false,
    reconnects: 0,          // successful connections after the first
    hello: null,            // the last `hello`
    scene: null,            // {robot, model_hash, matches} of the last `scene`
    sceneBodies: 0,         // bodies in the last scene
    sceneMeshes: 0,         // meshes the last scene announced
    meshesReceived: 0,      // `mesh` messages applied since the last scene
    posesReceived: 0,       // robot_pose messages, every stream
    smplReceived: 0,        // smpl_pose messages, every stream
    lastRootPosition: [0, 0, 0],   // root body of the shown stream, world, m
    renderFps: 0,           // frames rendered during the last full second
    framesRendered: 0,
    triangles: 0,           // drawn in the last frame of the last second
    detail: 'full',         // meshes drawn: 'full' or 'reduced' (view option "detail")
    softwareRenderer: false,   // WebGL on the CPU: "auto" detail starts reduced
    meshTriangles: { full: 0, reduced: 0 },   // visual mesh triangles loaded, at each detail
    reportsReceived: 0,
    plotPoints: 0,          // points added to the plots (one per plot per shown report)
    finalVerdicts: {},      // stream -> 'PASS' or 'FAIL: check, ...' of its final report
    replies: [],            // every `reply`
    errors: [],             // every `error`
    pongs: [],              // every `pong`
    gaps: 0,                // `gap` messages
    statuses: {},           // node -> its last `status` (this connection)
    streams: [],            // stream ids known (this connection)
    selectedStream: '',     // the stream shown
    notices: [],            // {level, text}: notices and the page's own problems
    messagesReceived: 0,
    decodeProblems: 0,      // messages that did not decode
    send: () => false,      // send(object): sends it as JSON; false when not connected
    selectStream: () => {}, // selectStream(id): shows that stream; null: automatic
  };
  window.kinemaConsole = hooks;
  return hooks;
}
