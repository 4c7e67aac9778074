# The whole pipeline on one host: generation -> retarget -> sim over ipc sockets in ${run_dir},
# and with --set web=true the web console watching and driving them.
#
#   build/nodes/kinema_launch launch/pipeline.yaml                 # Ctrl-C stops it
#   build/nodes/kinema_launch launch/pipeline.yaml --set run_dir=/tmp/kinema2 --set render=true
#   build/nodes/kinema_launch launch/pipeline.yaml --only retarget # one node alone
#   build/nodes/kinema_launch launch/pipeline.yaml --set web=true  # and the web console
#   build/nodes/kinema_launch launch/pipeline.yaml --print         # the resolved command lines
#
# Then send prompts to the generation node's command endpoint and watch the sim's reports, e.g.
#   build/nodes/kinema_prompt start "a person walks forward"   (append TEXT, stop, interactive)
#   build/nodes/kinema_topic echo sim/report --endpoint ipc:///tmp/kinema/sim.pub
# launch/run.sh does all of that, records, exports and summarises.
# (the format of this file: launch/README.md; the nodes' options: model/, retarget/, sim/ READMEs).
variables:
  run_dir: /tmp/kinema            # the ipc sockets live here
  assets: ${launch_dir}/../assets
  # The robot: a folder with retarget.yaml and sim.yaml, which name its model files
  # (assets/robots/: kinema_humanoid, unitree_g1, unitree_h1; retarget/README.md, "Your own robot").
  robot: ${assets}/robots/kinema_humanoid
  # The project's trained default model. Another one: --set model=DIR/model.yaml, e.g. a small
  # random-weight one written by `kinema_generation --write-random-model DIR` (it moves, but not
  # as asked).
  model: ${assets}/models/default/model.yaml
  # A sampling preset for the generation node (--set preset=ddpm25-bf16; docs/fast_sampling/);
  # empty: the model config's sampler, steps and weight precision.
  preset: ""
  report_dir: ${run_dir}/reports  # the sim node writes report files per finished stream here
  render: "false"                 # contact sheet and video in the report files (needs EGL)
  # The web console (web/README.md): --set web=true serves it on http://127.0.0.1:${web_port}/
  web: "false"
  web_port: "8470"
  log_level: info

stop_timeout_s: 5                 # SIGTERM, then SIGKILL after this long

nodes:
  generation:
    executable: kinema_generation
    args: [--model, "${model}", --log-level, "${log_level}",
           --set, "node.preset='${preset}'",  # quoted: empty stays a string
           --set, "node.pub_endpoint=ipc://${run_dir}/generation.pub",
           --set, "node.command_endpoint=ipc://${run_dir}/generation.cmd",
           # frames go out this far ahead of time: the retargeter's balance filter holds
           # balance.preview_frames (6 in the robots' retarget.yaml) before a frame is ready
           --set, "generation.publish_lead_frames=6"]
    restart: on-failure
    max_restarts: 3
    restart_delay_s: 0.5
    max_restart_delay_s: 4

  retarget:
    executable: kinema_retarget
    args: [--config, "${robot}/retarget.yaml", --log-level, "${log_level}",
           --set, "node.input_endpoints=[ipc://${run_dir}/generation.pub]",
           --set, "node.pub_endpoint=ipc://${run_dir}/retarget.pub",
           run]
    restart: on-failure
    max_restarts: 3
    restart_delay_s: 0.5
    max_restart_delay_s: 4

  sim:
    executable: kinema_sim
    args: [--config, "${robot}/sim.yaml", --log-level, "${log_level}",
           --set, "network.retarget_endpoint=ipc://${run_dir}/retarget.pub",
           --set, "network.pub_endpoint=ipc://${run_dir}/sim.pub",
           --set, "output_dir=${report_dir}", --set, "render.enabled=${render}",
           run]
    restart: on-failure
    max_restarts: 3
    restart_delay_s: 0.5
    max_restart_delay_s: 4

  web:
    executable: kinema_web
    enabled: "${web}"
    args: [--robot, "${robot}", --log-level, "${log_level}",
           --set, "web.port=${web_port}",
           --set, "network.generation_endpoint=ipc://${run_dir}/generation.pub",
           --set, "network.retarget_endpoint=ipc://${run_dir}/retarget.pub",
           --set, "network.sim_endpoint=ipc://${run_dir}/sim.pub",
           --set, "network.command_endpoint=ipc://${run_dir}/generation.cmd",
           --set, "network.pub_endpoint=ipc://${run_dir}/web.pub"]
    restart: on-failure
    max_restarts: 3
    restart_delay_s: 0.5
    max_restart_delay_s: 4
