// A process's incarnation: a random number drawn once at its start and carried by everything it
// publishes, so that a subscriber tells a publisher's restart (its counters start again) from a
// gap in what one process sent.
#pragma once

#include <cstdint>

namespace kinema::msgs {

// A new random, non-zero incarnation id (0 means "not given" on the wire).
uint64_t NewIncarnation();

}  // namespace kinema::msgs
