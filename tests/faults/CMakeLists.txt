# The fault suite: real processes and sockets under kill -9, malformed input, floods, damaged
# files, competing launchers and slow readers. Every case states what must not be lost, silent
# or hijacked.

# Malformed and edge-case commands against a real kinema_generation over a REQ socket, and
# malformed smpl_frame messages into a real kinema_retarget.
kinema_test(faults/command_corpus_test LIBS kinema::msgs LABELS integration
            BINS kinema_generation kinema_retarget)
