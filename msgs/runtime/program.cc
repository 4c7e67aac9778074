#include "msgs/runtime/program.h"

#include <cstdio>
#include <exception>
#include <string>

#include "msgs/runtime/config.h"

namespace kinema::msgs {
namespace {

int Fail(std::string_view program, const char* what, int status) {
  std::fprintf(stderr, "%.*s: error: %s\n", static_cast<int>(program.size()), program.data(), what);
  return status;
}

}  // namespace

void AddCommonOptions(CLI::App& app, CommonOptions* options) {
  app.add_option("--config", options->config_path, "YAML configuration file")
      ->check(CLI::ExistingFile);
  app.add_option(
      "--set", options->overrides,
      "override a configuration key, e.g. --set network.pub_endpoint=tcp://127.0.0.1:7000"
      " (repeatable)");
  app.add_option("--log-level", options->log_level, "trace, debug, info, warn or error")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error"}));
}

std::optional<int> ParseCommandLine(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : kExitUsage;
  }
  return std::nullopt;
}

int RunProgram(std::string_view program, const std::function<int()>& body) {
  try {
    return body();
  } catch (const ConfigError& e) {
    return Fail(program, e.what(), kExitUsage);
  } catch (const std::exception& e) {
    return Fail(program, e.what(), kExitFailure);
  }
}

int RunProgram(std::string_view program, CLI::App& app, int argc, char** argv,
               const std::function<int()>& body) {
  if (const std::optional<int> status = ParseCommandLine(app, argc, argv)) return *status;
  return RunProgram(program, body);
}

}  // namespace kinema::msgs
