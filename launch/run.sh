#!/usr/bin/env bash
# The main job: text prompts in, humanoid robot motion out, validated in MuJoCo, on this machine.
#
# Usage: launch/run.sh [options] [PROMPT...]
#   launch/run.sh                                   # "a person walks forward", then "a person
#                                                   # turns left and waves", 5 s each
#   launch/run.sh "a person jumps" "a person waves" # the first starts the stream, the others
#                                                   # are appended live
#   launch/run.sh --interactive                     # prompts from stdin; empty line/EOF/Ctrl-C ends
#   launch/run.sh --web                             # the web console: prints its URL, runs until
#                                                   # Ctrl-C; prompts come from the browser
# Options:
#   --out DIR            where everything goes (default ./out)
#   --max-duration S     seconds of motion per prompt (default 5)
#   --model FILE         the model config (default: the shipped assets/models/default/model.yaml)
#   --published RELEASE_DIR ST5_DIR
#                        the published MotionStreamer release and the sentence-t5-xxl folder:
#                        launch/use_published_weights.sh writes OUT/published_model.yaml for
#                        them and the demo runs on it (instead of --model)
#   --robot NAME|DIR     the robot: a shipped one (kinema_humanoid, unitree_g1, unitree_h1; the
#                        default kinema_humanoid) or a folder with retarget.yaml and sim.yaml
#   --preset NAME        an offered sampling preset for the model (docs/fast_sampling/)
#   --stream ID          the stream id (default demo; 1 to 64 letters, digits, _ - .)
#   --seed N             sampling seed (default 1)
#   --interactive        keep the pipeline running and read prompts from stdin
#   --web                the web console too (web/README.md); without --interactive the pipeline
#                        runs until Ctrl-C and the prompts come from the page
#   --web-port N         the console's port (default 8470)
#   --report-timeout S   how long to wait for the sim report after the stop (default 60)
#   --build-dir DIR      the build to run (default build/)
#   --no-setup           do not run launch/setup.sh first (it installs, configures and builds)
#
# Steps: setup; kinema_launch launch/pipeline.yaml (the three nodes, ipc sockets in a temporary
# run_dir, pictures on, report files in OUT/report/); kinema_bag records every topic into
# OUT/recording.kbag; kinema_prompt sends the prompts and, after the last one's duration, stops
# the stream; once the sim node has written OUT/report/<stream>/ the recorder and the nodes are
# stopped; kinema_convert exports OUT/motion_smpl.bvh and OUT/robot_motion.csv; a summary is
# printed. The nodes' output is in OUT/launch.log.
# Exit status: 0 the sim verdict is PASS, 3 it is FAIL, 1 an error, 2 a bad command line.
set -euo pipefail
export LC_NUMERIC=C  # the summary's printf reads jq's numbers

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="out"
duration=5
model=""
published=()
robot=""
preset=""
stream="demo"
seed=1
interactive=0
web=0
web_port=8470
report_timeout=60
build_dir="$root/build"
setup=1
prompts=()

usage() { sed -n '2,34p' "$0" | sed 's/^# \{0,1\}//'; }
bad() { printf 'run.sh: %s (see --help)\n' "$*" >&2; exit 2; }
die() { printf 'run.sh: error: %s\n' "$*" >&2; exit 1; }
say() { printf '[run] %s\n' "$*"; }
value() { [ $# -ge 2 ] && [ -n "$2" ] || bad "$1 needs a value"; }

while [ $# -gt 0 ]; do
  case "$1" in
    --out) value "$@"; out="$2"; shift ;;
    --max-duration) value "$@"; duration="$2"; shift ;;
    --model) value "$@"; model="$2"; shift ;;
    --published)
      [ $# -ge 3 ] && [ -n "$2" ] && [ -n "$3" ] || bad "--published needs RELEASE_DIR and ST5_DIR"
      published=("$2" "$3"); shift 2 ;;
    --robot) value "$@"; robot="$2"; shift ;;
    --preset) value "$@"; preset="$2"; shift ;;
    --stream) value "$@"; stream="$2"; shift ;;
    --seed) value "$@"; seed="$2"; shift ;;
    --interactive) interactive=1 ;;
    --web) web=1 ;;
    --web-port) value "$@"; web_port="$2"; shift ;;
    --report-timeout) value "$@"; report_timeout="$2"; shift ;;
    --build-dir) value "$@"; build_dir="$2"; shift ;;
    --no-setup) setup=0 ;;
    -h|--help) usage; exit 0 ;;
    --) shift; prompts+=("$@"); break ;;
    -*) bad "unknown option '$1'" ;;
    *) prompts+=("$1") ;;
  esac
  shift
done
[[ "$duration" =~ ^[0-9]+([.][0-9]+)?$ ]] && [ "$duration" != 0 ] ||
  bad "--max-duration must be a positive number of seconds, got '$duration'"
[[ "$report_timeout" =~ ^[0-9]+$ ]] || bad "--report-timeout must be whole seconds, got '$report_timeout'"
[[ "$seed" =~ ^[0-9]+$ ]] || bad "--seed must be a non-negative integer, got '$seed'"
# A stream id (msgs/README.md): 1 to 64 ASCII letters, digits, '_', '-', '.', not starting with
# '.' or '-'.
[[ "$stream" =~ ^[A-Za-z0-9_][A-Za-z0-9_.-]{0,63}$ ]] ||
  bad "--stream must be 1 to 64 letters, digits, '_', '-' or '.', not starting with '.' or '-', got '$stream'"
if [ "$interactive" -eq 1 ] && [ ${#prompts[@]} -gt 0 ]; then
  bad "--interactive reads the prompts from stdin: give no prompts on the command line"
fi
if [ "$web" -eq 1 ] && [ "$interactive" -eq 0 ] && [ ${#prompts[@]} -gt 0 ]; then
  bad "--web takes its prompts from the page: give no prompts on the command line"
fi
[[ "$web_port" =~ ^[0-9]+$ ]] && [ "$web_port" -ge 1 ] && [ "$web_port" -le 65535 ] ||
  bad "--web-port must be a port number 1..65535, got '$web_port'"

[ ${#prompts[@]} -gt 0 ] || prompts=("a person walks forward" "a person turns left and waves")
for p in "${prompts[@]}"; do [ -n "$p" ] || bad "an empty prompt"; done
if [ -n "$model" ] && [ ${#published[@]} -gt 0 ]; then
  bad "--model and --published both name the model: give one"
fi
if [ -n "$model" ]; then
  [ -f "$model" ] || bad "--model: no such file: $model"
  model="$(cd "$(dirname "$model")" && pwd)/$(basename "$model")"
fi

if [ -n "$robot" ]; then
  if [[ "$robot" != */* ]] && [ -d "$root/assets/robots/$robot" ]; then
    robot="$root/assets/robots/$robot"
  fi
  [ -d "$robot" ] || bad "--robot: '$robot' is neither a shipped robot ($(ls "$root/assets/robots" | paste -sd ' ')) nor a folder"
  for f in retarget.yaml sim.yaml; do
    [ -f "$robot/$f" ] || bad "--robot: $robot has no $f (kinema_robot suggest drafts both)"
  done
  robot="$(cd "$robot" && pwd)"
fi

if [ "$setup" -eq 1 ]; then
  "$root/launch/setup.sh" --build-dir "$build_dir" >&2
fi
bin="$build_dir/nodes"
for tool in kinema_launch kinema_bag kinema_prompt kinema_convert kinema_generation \
            kinema_retarget kinema_sim kinema_web; do
  [ -x "$bin/$tool" ] || die "$bin/$tool is not built (run launch/setup.sh, or pass --build-dir)"
done
command -v jq >/dev/null || die "jq is not installed (launch/setup.sh installs it)"

mkdir -p "$out"
out="$(cd "$out" && pwd)"
report="$out/report/$stream"
if [ ${#published[@]} -gt 0 ]; then
  say "the published model: ${published[0]}, text encoder ${published[1]}"
  "$root/launch/use_published_weights.sh" "${published[@]}" --out "$out/published_model.yaml" \
    --build-dir "$build_dir" >"$out/published_model.log" 2>&1 ||
    die "launch/use_published_weights.sh failed: $(tail -n 5 "$out/published_model.log")"
  model="$out/published_model.yaml"
fi
rm -rf "$out/report" "$out/recording.kbag" "$out/recording.kbag.idx" "$out/motion_smpl.bvh" \
  "$out/robot_motion.csv"
run_dir="$(mktemp -d /tmp/kinema_run.XXXXXX)"
launch_pid=""
record_pid=""

# Stops what is still running (the recorder first, so it sees the nodes' last messages).
stop_all() {
  if [ -n "$record_pid" ]; then
    kill -TERM "$record_pid" 2>/dev/null || true
    wait "$record_pid" 2>/dev/null || true
    record_pid=""
  fi
  if [ -n "$launch_pid" ]; then
    kill -TERM "$launch_pid" 2>/dev/null || true
    launch_status=0
    wait "$launch_pid" 2>/dev/null || launch_status=$?
    launch_pid=""
  fi
}
cleanup() {
  stop_all
  rm -rf "$run_dir"
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

# Tail of the nodes' log, for an error message.
log_tail() { printf '\n--- last lines of %s:\n' "$out/launch.log" >&2; tail -n 15 "$out/launch.log" >&2; }
alive() { kill -0 "$launch_pid" 2>/dev/null || { log_tail; die "kinema_launch ended early"; }; }

sets=(--set "run_dir=$run_dir" --set render=true --set "report_dir=$out/report")
[ -z "$model" ] || sets+=(--set "model=$model")
[ -z "$robot" ] || sets+=(--set "robot=$robot")
[ -z "$preset" ] || sets+=(--set "preset=$preset")
[ "$web" -eq 0 ] || sets+=(--set web=true --set "web_port=$web_port")
say "starting the pipeline: sockets in $run_dir, log in $out/launch.log"
# Both in their own session: Ctrl-C at the terminal reaches this script and kinema_prompt only
# (which stops the stream); the cleanup stops these two.
setsid "$bin/kinema_launch" "$root/launch/pipeline.yaml" "${sets[@]}" >"$out/launch.log" 2>&1 &
launch_pid=$!
setsid "$bin/kinema_bag" record "$out/recording.kbag" -e "ipc://$run_dir/generation.pub" \
  -e "ipc://$run_dir/retarget.pub" -e "ipc://$run_dir/sim.pub" >"$out/record.log" 2>&1 &
record_pid=$!

# Ready when the recording holds every node's heartbeat and the robot description: the nodes
# are up and the recorder is connected to all three.
say "waiting for the three nodes"
for ((i = 0; ; i++)); do
  info="$("$bin/kinema_bag" info "$out/recording.kbag" 2>/dev/null || true)"
  ready=1
  for topic in generation/status retarget/status sim/status robot/description; do
    grep -q "^  $topic " <<<"$info" || ready=0
  done
  [ "$ready" -eq 0 ] || break
  alive
  kill -0 "$record_pid" 2>/dev/null || die "kinema_bag record ended early: $(cat "$out/record.log")"
  if [ "$i" -ge 600 ]; then log_tail; die "the nodes did not start within 60 s"; fi
  sleep 0.1
done

if [ "$web" -eq 1 ]; then
  for ((i = 0; ; i++)); do
    url="$(sed -n 's|.*\[web\] \[info\] serving \(http://[^ ]*\) .*|\1|p' "$out/launch.log" | tail -n 1)"
    [ -z "$url" ] || break
    alive
    if [ "$i" -ge 300 ]; then log_tail; die "the web console did not start within 30 s"; fi
    sleep 0.1
  done
  say "the web console: $url"
fi

prompt() {
  "$bin/kinema_prompt" -e "ipc://$run_dir/generation.cmd" --stream "$stream" \
    --max-duration "$duration" --timeout 30 "$@"
}
if [ "$web" -eq 1 ] && [ "$interactive" -eq 0 ]; then
  # Prompts come from the page; Ctrl-C (or SIGTERM) ends the run.
  say "open $url in a browser; Ctrl-C stops the pipeline"
  stopped=0
  trap 'stopped=1' INT TERM
  while [ "$stopped" -eq 0 ] && kill -0 "$launch_pid" 2>/dev/null; do sleep 0.5; done
  trap 'exit 130' INT
  trap 'exit 143' TERM
  [ "$stopped" -eq 1 ] || { log_tail; die "kinema_launch ended early"; }
  launch_status=0
  stop_all
  echo
  echo "Kinema web console run: sockets were in $run_dir"
  found=0
  for json in "$out"/report/*/report.json; do
    [ -f "$json" ] || continue
    found=1
    jq -r '"  stream \"\(.stream)\": \(if .passed then "PASS" else "FAIL" end) (\(.metrics.frames) frames)"' "$json"
  done
  [ "$found" -eq 1 ] || echo "  no stream finished (reports are written when a stream ends)"
  echo "files:"
  echo "  $out/recording.kbag (kinema_bag info / play; kinema_convert bvh|csv --stream ID)"
  echo "  $out/report/ (one folder per finished stream)"
  echo "  $out/launch.log (the nodes' output)"
  exit 0
elif [ "$interactive" -eq 1 ]; then
  say "type prompts, one a line (the first starts the motion, each next one changes it);"
  say "an empty line, \"stop\", Ctrl-D or Ctrl-C ends and exports"
  trap ':' INT  # Ctrl-C ends kinema_prompt (which stops the stream), not this script
  prompt --seed "$seed" interactive || true
  trap 'exit 130' INT
  prompts=()
  # A started stream's frames may still be on their way into the recording (a loaded machine):
  # give them a few seconds before concluding that nothing was sent.
  for ((i = 0; ; i++)); do
    grep -q "^  motion/smpl " <<<"$("$bin/kinema_bag" info "$out/recording.kbag" 2>/dev/null)" &&
      break
    [ "$i" -lt 100 ] || die "no prompt was sent: nothing to export"
    alive
    sleep 0.1
  done
else
  for i in "${!prompts[@]}"; do
    if [ "$i" -eq 0 ]; then
      prompt --seed "$seed" start "${prompts[$i]}" || { log_tail; die "the start was not accepted"; }
    else
      prompt append "${prompts[$i]}" || { log_tail; die "the append was not accepted"; }
    fi
    sleep "$duration"  # the prompt's motion plays in real time
    alive
  done
  prompt stop || { log_tail; die "the stop was not accepted"; }
fi

say "waiting for the sim report in $report"
for ((i = 0; ; i++)); do
  [ ! -s "$report/report.md" ] || break  # written after report.json and the pictures
  alive
  if [ "$i" -ge $((report_timeout * 10)) ]; then
    log_tail
    die "no sim report in $report within $report_timeout s after the stop"
  fi
  sleep 0.1
done
launch_status=0
stop_all
[ "$launch_status" -eq 0 ] ||
  say "warning: kinema_launch exited with status $launch_status (see $out/launch.log)"

convert_log="$("$bin/kinema_convert" bvh "$out/recording.kbag" "$out/motion_smpl.bvh" \
  --stream "$stream")" || die "exporting the BVH failed"
convert_log+=$'\n'"$("$bin/kinema_convert" csv "$out/recording.kbag" "$out/robot_motion.csv" \
  --stream "$stream")" || die "exporting the CSV failed"

json="$report/report.json"
passed="$(jq -r '.passed' "$json")" || die "$json is not readable JSON"
verdict=FAIL
[ "$passed" != true ] || verdict=PASS
counts="$("$bin/kinema_bag" info "$out/recording.kbag")"
count() { sed -n "s|^  $1  (.*)  \([0-9]*\) messages\$|\1|p" <<<"$counts"; }
echo
jq -r --arg v "$verdict" '[.checks[] | select(.advisory | not)] as $judged |
  "Kinema: \($v), \([$judged[] | select(.passed)] | length) of \($judged | length) checks passed (stream \"\(.stream)\", robot \(.robot))"' "$json"
if [ ${#prompts[@]} -gt 0 ]; then
  echo "prompts (${duration} s of motion each):"
  for p in "${prompts[@]}"; do echo "  \"$p\""; done
fi
echo "frames: $(count motion/smpl) generated, $(count robot/frame) retargeted, $(jq -r '.metrics |
  "\(.frames) validated (\((.duration_s * 100 | round) / 100) s); lost \(.input_frames_missing) missing + \(.input_frames_late) late, \(.input_frames_rejected) rejected"' "$json")"
echo "key metrics:"
jq -r '.checks[] | select(.name | IN("penetration", "foot_sliding", "joint_limits", "joint_speed",
    "self_collision", "support_force", "zmp", "tracking", "no_fall", "assistance"))
  | [.name, .metric, (.value // "nan"), .op, (.threshold // "inf"),
     (if .advisory then (if .passed then "pass (advisory)" else "fail (advisory)" end)
      elif .passed then "pass" else "FAIL" end)] | @tsv' \
  "$json" | while IFS=$'\t' read -r name metric value op threshold result; do
  printf '  %-14s %-38s %9.4g  (%s %g)  %s\n' "$name" "$metric" "$value" "$op" "$threshold" "$result"
done
failed="$(jq -r '[.checks[] | select((.passed | not) and (.advisory | not)) | .name] | join(", ")' \
  "$json")"
[ -z "$failed" ] || echo "failed checks: $failed (all in $report/report.md)"
echo "files:"
sed 's/^/  /' <<<"$convert_log"
echo "  $out/recording.kbag (kinema_bag info / play)"
echo "  $report/ (report.md, report.json, plots, $(jq -r '[.files.contact_sheet, .files.video] | map(select(. != null)) | join(", ")' "$json"))"
echo "  $out/launch.log (the nodes' output)"
[ "$verdict" = PASS ] || exit 3
