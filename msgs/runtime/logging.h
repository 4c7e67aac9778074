// Leveled logging with timestamps and the node's name. Nothing is registered globally: a
// node's main creates the logger and passes it to whatever needs it.
#pragma once

#include <spdlog/logger.h>

#include <memory>
#include <string_view>

namespace kinema::msgs {

// A logger writing "[2026-12-12 05:27:53.123] [retarget] [info] text" to stderr.
// Throws ConfigError for an unknown level name. The logger is not registered globally.
std::shared_ptr<spdlog::logger> MakeLogger(std::string_view node, std::string_view level);

}  // namespace kinema::msgs
