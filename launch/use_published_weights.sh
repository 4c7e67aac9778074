#!/usr/bin/env bash
# Makes the published MotionStreamer release usable by Kinema: writes a model config for it,
# checks it loads, and prints the commands that run it.
#
# Usage: launch/use_published_weights.sh RELEASE_DIR ST5_DIR [options]
#   RELEASE_DIR      the published release folder: Causal_TAE/net_last.pth,
#                    Experiments/t2m_model/latest.pth, humanml3d_272/mean_std/{Mean,Std}.npy,
#                    reference_end_latent_t2m_272.npy
#   ST5_DIR          the sentence-t5-xxl folder as published (sentence-transformers/
#                    sentence-t5-xxl: modules.json, config.json, spiece.model,
#                    model.safetensors, 1_Pooling/, 2_Dense/, ...): any prompt is encoded.
#                    An embedding table (.json, launch/write_embeddings.py) instead takes only
#                    the prompts in it.
# Options:
#   --cache TABLE    with ST5_DIR: an embedding table whose prompts are answered from it
#   --config FILE    the sizes (default assets/configs/motionstreamer_published.yaml); its
#                    `files:` paths are taken relative to RELEASE_DIR
#   --out FILE       the model config to write (default RELEASE_DIR/kinema_model.yaml)
#   --build-dir DIR  the build whose kinema_generation checks the model (default build/)
#
# Steps: every file of the config's `files:` section (resolved against RELEASE_DIR) and the
# text encoder must exist; the config is written with those paths absolute and `text_encoder`
# set to the folder (or the table); `kinema_generation --model OUT --check-model` loads it as
# the node would; then the commands that run the demo and the node on it are printed.
# Exit status: 0 the model loads, 1 an error (a missing file, a failed check), 2 a bad command
# line.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
config="$root/assets/configs/motionstreamer_published.yaml"
out=""
cache=""
build_dir="$root/build"
positional=()

usage() { sed -n '2,26p' "$0" | sed 's/^# \{0,1\}//'; }
bad() { printf 'use_published_weights.sh: %s (see --help)\n' "$*" >&2; exit 2; }
die() { printf 'use_published_weights.sh: error: %s\n' "$*" >&2; exit 1; }
value() { [ $# -ge 2 ] && [ -n "$2" ] || bad "$1 needs a value"; }
absolute() { echo "$(cd "$(dirname "$1")" && pwd)/$(basename "$1")"; }

while [ $# -gt 0 ]; do
  case "$1" in
    --config) value "$@"; config="$2"; shift ;;
    --cache) value "$@"; cache="$2"; shift ;;
    --out) value "$@"; out="$2"; shift ;;
    --build-dir) value "$@"; build_dir="$2"; shift ;;
    -h|--help) usage; exit 0 ;;
    -*) bad "unknown option '$1'" ;;
    *) positional+=("$1") ;;
  esac
  shift
done
[ ${#positional[@]} -eq 2 ] ||
  bad "expected RELEASE_DIR and ST5_DIR, got ${#positional[@]} arguments"
[ -d "${positional[0]}" ] || die "the release folder ${positional[0]} does not exist"
release="$(cd "${positional[0]}" && pwd)"
if [ -d "${positional[1]}" ]; then
  [ -f "${positional[1]}/modules.json" ] ||
    die "${positional[1]} is not a sentence-transformers folder (no modules.json; the published one is sentence-transformers/sentence-t5-xxl)"
  encoder_kind="sentence-t5"
  encoder_path="$(cd "${positional[1]}" && pwd)"
elif [ -f "${positional[1]}" ]; then
  [ -z "$cache" ] || bad "--cache goes with a sentence-t5 folder, not with a table"
  encoder_kind="table"
  encoder_path="$(absolute "${positional[1]}")"
else
  die "${positional[1]} does not exist (the sentence-t5-xxl folder, or an embedding table)"
fi
if [ -n "$cache" ]; then
  [ -f "$cache" ] || die "the cache table $cache does not exist"
  cache="$(absolute "$cache")"
fi
[ -f "$config" ] || die "the sizes config $config does not exist"
[ -n "$out" ] || out="$release/kinema_model.yaml"
generation="$build_dir/nodes/kinema_generation"
[ -x "$generation" ] || die "$generation is not built (run launch/setup.sh, or pass --build-dir)"

# What each file of the config is, for the error when one is missing.
describe() {
  case "$1" in
    tae_weights) echo "the Causal TAE weights (published: Causal_TAE/net_last.pth)" ;;
    transformer_weights) echo "the text-to-motion transformer weights (published: Experiments/t2m_model/latest.pth)" ;;
    mean) echo "the feature mean (published: humanml3d_272/mean_std/Mean.npy)" ;;
    std) echo "the feature standard deviation (published: humanml3d_272/mean_std/Std.npy)" ;;
    end_latent) echo "the reference end latent (published: reference_end_latent_t2m_272.npy)" ;;
    *) echo "files.$1" ;;
  esac
}

# The config, line by line, with the `files:` values resolved against the release folder and
# the `text_encoder:` section replaced by the encoder. The config is ours (block YAML, one key a
# line), so a line-based rewrite is enough. The resolved files also go to $list as
# "key<TAB>path" lines, for the checks below.
rewrite() {
  awk -v release="$release" -v kind="$encoder_kind" -v encoder="$encoder_path" -v cache="$cache" \
      -v list="$list" -v q="'" '
    function quoted(s) { gsub(/\\/, "\\\\", s); gsub(/"/, "\\\"", s); return "\"" s "\"" }
    /^[A-Za-z_]+:/ {
      section = $1; sub(/:.*/, "", section)
      if (section == "text_encoder") {
        print "text_encoder:"
        print "  kind: " kind
        print "  path: " quoted(encoder)
        if (cache != "") print "  cache: " quoted(cache)
        next
      }
    }
    section == "text_encoder" { next }
    section == "files" && /^[ ]+[a-z_]+:/ {
      line = $0
      sub(/[ ]+#.*$/, "", line)                     # a trailing comment
      key = line; sub(/^[ ]+/, "", key); sub(/:.*$/, "", key)
      path = line; sub(/^[^:]*:[ ]*/, "", path)
      gsub("^[\"" q "]|[\"" q "]$", "", path)       # optional quotes
      if (path == "") { print; next }                # e.g. no end_latent: the TAE computes it
      if (path !~ /^\//) path = release "/" path
      print "  " key ": " quoted(path)
      print key "\t" path > list
      next
    }
    { print }
  ' "$config"
}

tmp="$(mktemp)"
list="$(mktemp)"
trap 'rm -f "$tmp" "$list"' EXIT
{
  echo "# Written by launch/use_published_weights.sh from $config"
  echo "# for the release $release and the text encoder $encoder_path."
  rewrite
} >"$tmp"
if ! grep -q '^text_encoder:' "$tmp"; then
  printf 'text_encoder:\n  kind: %s\n  path: "%s"\n' "$encoder_kind" "$encoder_path" >>"$tmp"
  [ -z "$cache" ] || printf '  cache: "%s"\n' "$cache" >>"$tmp"
fi
[ -s "$list" ] || die "$config has no files: section (the weights and statistics)"
while IFS=$'\t' read -r key path; do
  [ -f "$path" ] || die "missing $path: $(describe "$key")"
done <"$list"

mkdir -p "$(dirname "$out")"
out="$(absolute "$out")"
cp "$tmp" "$out"
echo "wrote $out"

echo "checking it: $generation --model $out --check-model"
"$generation" --model "$out" --check-model || die "the model in $out does not load (see above)"

run_sh="$root/launch/run.sh"
[ "$build_dir" = "$root/build" ] || run_sh+=" --build-dir $(printf '%q' "$build_dir")"
model_arg="$(printf '%q' "$out")"
cat <<EOF

The model is ready; $([ "$encoder_kind" = table ] && echo "every prompt must be in the table" ||
  echo "sentence-T5 encodes any prompt"). The demo (the three nodes, a recording,
the sim report and the exports in ./out):
  $run_sh --model $model_arg "a person walks forward" "a person turns left and waves"
In exact mode (the published 50-step DDPM, the default) it runs slower than real time on two
cores; add --preset ddpm25-bf16 or another offered preset (docs/fast_sampling/; speeds in
docs/results.md) to keep up live. The generation node alone:
  $(printf '%q' "$generation") --model $model_arg --preset ddpm25-bf16
  $(printf '%q' "$build_dir/nodes/kinema_prompt") start "a person walks forward"   # another shell
EOF
