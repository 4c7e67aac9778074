# The fault suite: real processes and sockets under kill -9, malformed input, floods, damaged
# files, competing launchers and slow readers. Every case states what must not be lost, silent
# or hijacked.

# A second kinema_launch on a run directory in use, and a second node on an ipc endpoint in use:
# refused at once naming the first, which goes on serving.
kinema_test(faults/two_launchers_test LIBS kinema::msgs LABELS integration
            BINS kinema_launch kinema_topic kinema_retarget)
