// How every program of nodes/ parses its command line, runs and ends: the options all of them
// take, one exit-status convention and one error format.
//
//   0  success
//   1  a failure while running (a file that cannot be read, an endpoint that cannot be bound)
//   2  a bad command line or configuration (CLI11's message, or a msgs::ConfigError)
// Errors are one line on stderr: "<program>: error: <what>".
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace kinema::msgs {

// Options every node and tool takes on its command line.
struct CommonOptions {
  std::string config_path;             // --config FILE (YAML)
  std::vector<std::string> overrides;  // --set key=value, repeatable, applied after the file
  std::string log_level = "info";      // --log-level trace|debug|info|warn|error
};
void AddCommonOptions(CLI::App& app, CommonOptions* options);

inline constexpr int kExitFailure = 1;
inline constexpr int kExitUsage = 2;

// Parses the command line into `app`'s options. Returns the exit status when the program ends
// here: 0 after --help, kExitUsage (with CLI11's message) for a bad command line; nullopt when it
// goes on.
std::optional<int> ParseCommandLine(CLI::App& app, int argc, char** argv);

// Runs `body` and returns its exit status. Whatever it throws ends the program with one line
// "<program>: error: <what>" on stderr and kExitUsage for a msgs::ConfigError, kExitFailure for
// anything else.
int RunProgram(std::string_view program, const std::function<int()>& body);

// Both: the whole of a main after its options are declared.
int RunProgram(std::string_view program, CLI::App& app, int argc, char** argv,
               const std::function<int()>& body);

}  // namespace kinema::msgs
