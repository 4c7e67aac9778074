#include "msgs/runtime/logging.h"

#include <spdlog/sinks/stdout_color_sinks.h>

#include "msgs/runtime/config.h"

namespace kinema::msgs {

std::shared_ptr<spdlog::logger> MakeLogger(std::string_view node, std::string_view level) {
  const spdlog::level::level_enum parsed = spdlog::level::from_str(std::string(level));
  if (parsed == spdlog::level::off && level != "off") {
    throw ConfigError("log level \"" + std::string(level) +
                      "\": expected trace, debug, info, warn or error");
  }
  auto sink = std::make_shared<spdlog::sinks::stderr_color_sink_mt>();
  auto logger = std::make_shared<spdlog::logger>(std::string(node), std::move(sink));
  logger->set_pattern("[%Y-%m-%d %H:%M:%S.%e] [%n] [%^%l%$] %v");
  logger->set_level(parsed);
  logger->flush_on(spdlog::level::warn);
  return logger;
}

}  // namespace kinema::msgs
