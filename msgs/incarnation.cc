#include "msgs/incarnation.h"

#include <random>

namespace kinema::msgs {

uint64_t NewIncarnation() {
  std::random_device device;
  uint64_t id = 0;
  while (id == 0) id = (static_cast<uint64_t>(device()) << 32) ^ device();
  return id;
}

}  // namespace kinema::msgs
