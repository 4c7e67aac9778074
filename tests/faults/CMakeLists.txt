# The fault suite: real processes and sockets under kill -9, malformed input, floods, damaged
# files, competing launchers and slow readers. Every case states what must not be lost, silent
# or hijacked.

# 200 starts at once against kinema_generation: replies, refusals by capacity, real time kept,
# one end-of-stream frame per stream (stop and shutdown).
kinema_test(faults/start_flood_test LIBS kinema::msgs LABELS integration BINS kinema_generation)
