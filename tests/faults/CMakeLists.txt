# The fault suite: real processes and sockets under kill -9, malformed input, floods, damaged
# files, competing launchers and slow readers. Every case states what must not be lost, silent
# or hijacked.
