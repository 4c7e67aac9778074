# The programs of nodes/ end to end, as a user runs them: real files in, exit status and
# messages checked.
set(data ${KINEMA_SHARED_DIR}/data)
set(out ${CMAKE_CURRENT_BINARY_DIR})

# kinema_convert on recordings the test writes, and on the real files.
kinema_test(nodes/convert_test LIBS kinema::motion kinema::retarget LABELS integration
            BINS kinema_convert)
add_test(NAME convert_bvh COMMAND kinema_convert bvh
                ${data}/clip_000000_272.npy ${out}/convert_clip.bvh --fps-in 60 --fps-out 30)
add_test(NAME convert_amass COMMAND kinema_convert amass
                ${data}/amass_sample_smplh.npz ${out}/convert_272.npy)
add_test(NAME convert_rejects_bad_input COMMAND sh -c
  "out=$(\"$0\" bvh \"$1\" /dev/null 2>&1); rc=$?; echo \"$out\"; [ $rc -eq 1 ] && echo \"$out\" | grep -q 'kinema_convert: error: .*not a .npy file'"
  $<TARGET_FILE:kinema_convert> ${data}/amass_sample_smplh.npz)

# kinema_generation --preset: an offered preset loads (sampler, steps and weights as it says);
# an unknown one and one the quality guard failed exit 1 naming it and the offered ones.
add_test(NAME generation_preset_offered COMMAND sh -c
  "out=$(\"$0\" --preset ddpm25-bf16 --check-model 2>&1); echo \"$out\"; echo \"$out\" | grep -q 'sampler ddpm, 25 steps' && echo \"$out\" | grep -q 'weights: transformer bfloat16, head bfloat16, head modulation bfloat16'"
  $<TARGET_FILE:kinema_generation>)
add_test(NAME generation_preset_rejected COMMAND sh -c
  "a=$(\"$0\" --preset turbo --check-model 2>&1); ra=$?; b=$(\"$0\" --preset dpm10 --check-model 2>&1); rb=$?; echo \"$a\"; echo \"$b\"; [ $ra -eq 1 ] && [ $rb -eq 1 ] && echo \"$a\" | grep -q \"'turbo' is unknown; offered: exact\" && echo \"$b\" | grep -q \"'dpm10' is not offered: it did not pass the quality guard\""
  $<TARGET_FILE:kinema_generation>)

# kinema_dataset end to end: a small data set, its stats, and a bad family name (status 1).
add_test(NAME dataset_generate COMMAND sh -c
  "rm -rf \"$1\" && \"$0\" generate \"$1\" --count 40 --seed 5 && \"$0\" stats \"$1\" | grep -q 'clips 40'"
  $<TARGET_FILE:kinema_dataset> ${out}/dataset_cli)
add_test(NAME dataset_rejects_bad_family COMMAND sh -c
  "out=$(\"$0\" generate /tmp/kinema_dataset_unused --count 2 --families walk,fly 2>&1); rc=$?; echo \"$out\"; [ $rc -eq 1 ] && echo \"$out\" | grep -q \"unknown motion family 'walk'\""
  $<TARGET_FILE:kinema_dataset>)
# Deterministic: two runs with one seed (1 and 2 threads) give identical trees, another seed not.
add_test(NAME dataset_generate_is_deterministic COMMAND sh -c
  "rm -rf \"$1\" && mkdir -p \"$1\" && \"$0\" generate \"$1/a\" -n 30 -s 9 -j 1 && \"$0\" generate \"$1/b\" -n 30 -s 9 -j 2 && \"$0\" generate \"$1/c\" -n 30 -s 10 && diff -r \"$1/a\" \"$1/b\" && ! diff -rq \"$1/a\" \"$1/c\" >/dev/null"
  $<TARGET_FILE:kinema_dataset> ${out}/dataset_determinism)
# A bad command line exits 2 naming the option; a non-empty folder that is no data set exits 1.
add_test(NAME dataset_rejects_bad_arguments COMMAND sh -c
  "out=$(\"$0\" generate /tmp/kinema_dataset_unused --count 0 2>&1); [ $? -eq 2 ] && echo \"$out\" | grep -q -- '--count' && out=$(\"$0\" generate /tmp/kinema_dataset_unused --max-seconds 30 2>&1); [ $? -eq 2 ] && echo \"$out\" | grep -q -- '--max-seconds' && rm -rf \"$1\" && mkdir -p \"$1\" && touch \"$1/keep\" && out=$(\"$0\" generate \"$1\" --count 2 2>&1); [ $? -eq 1 ] && echo \"$out\" | grep -q 'holds no data set' && [ ! -e \"$1/motions\" ]"
  $<TARGET_FILE:kinema_dataset> ${out}/dataset_foreign)
# A family weight must be NAME=FACTOR with FACTOR > 0 (status 2, naming the option) and name a
# family of the registry (status 1, naming it).
add_test(NAME dataset_rejects_bad_family_weight COMMAND sh -c
  "out=$(\"$0\" generate /tmp/kinema_dataset_unused --count 2 --family-weight spin=0 2>&1); [ $? -eq 2 ] && echo \"$out\" | grep -q -- '--family-weight' && out=$(\"$0\" generate /tmp/kinema_dataset_unused --count 2 --family-weight spin 2>&1); [ $? -eq 2 ] && echo \"$out\" | grep -q 'NAME=FACTOR' && out=$(\"$0\" generate /tmp/kinema_dataset_unused --count 2 --family-weight moonwalk=2 2>&1); [ $? -eq 1 ] && echo \"$out\" | grep -q \"unknown motion family 'moonwalk'\""
  $<TARGET_FILE:kinema_dataset>)
# Layered, three-segment, digit and distance clips: listed by --help, written and counted in
# dataset.json, a share outside [0, 1] refused (status 2, naming the option).
add_test(NAME dataset_generate_layers_sequences_amounts COMMAND sh -c
  "h=$(\"$0\" generate --help) && for o in --layered --three-segment --digits --distances; do echo \"$h\" | grep -q -- \"$o\" || exit 1; done && rm -rf \"$1\" && \"$0\" generate \"$1\" -n 30 -s 4 --layered 0.3 --three-segment 0.3 --digits 0.5 --distances 0.5 && grep -q '\"layered_clips\"' \"$1/dataset.json\" && grep -q '\"three_segment_clips\"' \"$1/dataset.json\" && out=$(\"$0\" generate /tmp/kinema_dataset_unused --count 2 --digits 2 2>&1); [ $? -eq 2 ] && echo \"$out\" | grep -q -- '--digits'"
  $<TARGET_FILE:kinema_dataset> ${out}/dataset_layers)

# kinema_retarget's batch tools on the real clip, and a bad file -> message, status 1.
add_test(NAME retarget_batch_csv COMMAND kinema_retarget batch
                ${data}/clip_000000_272.npy ${out}/retarget_clip.csv)
add_test(NAME retarget_batch_g1_npz COMMAND kinema_retarget
                --config ${PROJECT_SOURCE_DIR}/assets/robots/unitree_g1/retarget.yaml
                --robot ${KINEMA_SHARED_DIR}/robots/unitree_g1/g1_mj222.xml
                batch ${data}/amass_sample_smplh.npz ${out}/retarget_g1.npz)
add_test(NAME retarget_metrics_json COMMAND kinema_retarget metrics --json
                --mirror ${data}/clip_000000_272.npy)
set_tests_properties(retarget_metrics_json PROPERTIES
                     PASS_REGULAR_EXPRESSION "\"joint_limit_violations\": 0,")
add_test(NAME retarget_rejects_bad_input COMMAND sh -c
  "out=$(\"$0\" batch \"$1\" /tmp/x.csv 2>&1); rc=$?; echo \"$out\"; [ $rc -eq 1 ] && echo \"$out\" | grep -q 'kinema_retarget: error: .*unknown motion format'"
  $<TARGET_FILE:kinema_retarget> ${data}/clip_000000.bvh)

# kinema_keys: a key pair written and its public key shown; an existing file refused (status 1).
add_test(NAME keys_generate_and_show COMMAND sh -c
  "rm -rf \"$1\" && out=$(\"$0\" generate sim --dir \"$1\") && key=$(\"$0\" show \"$1/sim.pub\") && [ $(printf %s \"$key\" | wc -c) -eq 40 ] && echo \"$out\" | grep -qF \"$key\" && [ $(stat -c %a \"$1/sim.key\") = 600 ] && out=$(\"$0\" generate sim --dir \"$1\" 2>&1); [ $? -eq 1 ] && echo \"$out\" | grep -q 'exists (--force replaces it)'"
  $<TARGET_FILE:kinema_keys> ${out}/keys)

# The doctor runs end to end and finds every dependency working.
add_test(NAME doctor COMMAND kinema_doctor --threads 2)

set_tests_properties(convert_bvh convert_amass convert_rejects_bad_input dataset_generate
                     dataset_rejects_bad_family dataset_generate_is_deterministic
                     dataset_rejects_bad_arguments dataset_rejects_bad_family_weight
                     dataset_generate_layers_sequences_amounts
                     retarget_batch_csv retarget_batch_g1_npz retarget_metrics_json
                     retarget_rejects_bad_input keys_generate_and_show doctor
                     PROPERTIES LABELS integration)
set_tests_properties(generation_preset_offered generation_preset_rejected PROPERTIES LABELS model)
