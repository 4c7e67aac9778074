# The fault suite: real processes and sockets under kill -9, malformed input, floods, damaged
# files, competing launchers and slow readers. Every case states what must not be lost, silent
# or hijacked.
kinema_test(faults/node_kill_test LIBS kinema::msgs nlohmann_json::nlohmann_json LABELS faults
            BINS kinema_launch kinema_generation kinema_retarget kinema_sim kinema_topic)
kinema_test(faults/slow_subscriber_test LIBS kinema::msgs kinema::dataset LABELS faults
            BINS kinema_retarget)
# A recording with a flipped byte in the middle: one record lost, the damage reported.
kinema_test(faults/damaged_recording_test LIBS kinema::msgs LABELS faults BINS kinema_bag)
# A second kinema_launch on a run directory in use, and a second node on an ipc endpoint in use:
# refused at once naming the first, which goes on serving.
kinema_test(faults/two_launchers_test LIBS kinema::msgs LABELS faults
            BINS kinema_launch kinema_topic kinema_retarget)
# Malformed and edge-case commands against a real kinema_generation over a REQ socket, and
# malformed smpl_frame messages into a real kinema_retarget.
kinema_test(faults/command_corpus_test LIBS kinema::msgs LABELS faults
            BINS kinema_generation kinema_retarget)
# 200 starts at once against kinema_generation: replies, refusals by capacity, real time kept,
# one end-of-stream frame per stream (stop and shutdown).
kinema_test(faults/start_flood_test LIBS kinema::msgs LABELS faults BINS kinema_generation)
