# The fault suite: real processes and sockets under kill -9, malformed input, floods, damaged
# files, competing launchers and slow readers. Every case states what must not be lost, silent
# or hijacked.

# A recording with a flipped byte in the middle: one record lost, the damage reported.
kinema_test(faults/damaged_recording_test LIBS kinema::msgs LABELS integration BINS kinema_bag)
