// kinema_doctor: exercises every dependency the project uses and prints what it found.
// Exit status 0 when every check passed, 1 when one failed, 2 on a bad command line.
#include <cstdio>
#include <exception>
#include <nlohmann/json.hpp>
#include <vector>

#include "model/dependency_check.h"
#include "msgs/runtime/dependency_check.h"
#include "msgs/runtime/program.h"
#include "retarget/dependency_check.h"
#include "sim/dependency_check.h"

namespace {

using kinema::msgs::DependencyCheck;

void Append(std::vector<DependencyCheck>* all, std::vector<DependencyCheck> more) {
  for (auto& check : more) all->push_back(std::move(check));
}

void PrintText(const std::vector<DependencyCheck>& checks) {
  std::printf("kinema %s dependency report\n", KINEMA_VERSION);
  for (const DependencyCheck& c : checks) {
    std::printf("  %-4s %-18s %-24s %s\n", c.ok ? "ok" : "FAIL", c.name.c_str(), c.version.c_str(),
                c.detail.c_str());
  }
}

void PrintJson(const std::vector<DependencyCheck>& checks) {
  nlohmann::json out = {{"kinema", KINEMA_VERSION}, {"checks", nlohmann::json::array()}};
  for (const DependencyCheck& c : checks) {
    out["checks"].push_back(
        {{"name", c.name}, {"version", c.version}, {"ok", c.ok}, {"detail", c.detail}});
  }
  std::printf("%s\n", out.dump(2).c_str());
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("Exercises every dependency of kinema and prints what it found.");
  kinema::model::TorchRuntimeConfig torch_config;
  bool json = false;
  app.add_option("--threads", torch_config.intra_op_threads,
                 "LibTorch intra-op threads (0 = all cores)")
      ->check(CLI::NonNegativeNumber);
  app.add_flag("--json", json, "print the report as JSON");

  return kinema::msgs::RunProgram("kinema_doctor", app, argc, argv, [&] {
    zmq::context_t context;
    std::vector<DependencyCheck> checks;
    Append(&checks, kinema::model::CheckDependencies(torch_config));
    Append(&checks, kinema::msgs::CheckDependencies(context));
    Append(&checks, kinema::retarget::CheckDependencies());
    Append(&checks, kinema::sim::CheckDependencies());
    json ? PrintJson(checks) : PrintText(checks);
    for (const DependencyCheck& c : checks) {
      if (!c.ok) return 1;
    }
    return 0;
  });
}
