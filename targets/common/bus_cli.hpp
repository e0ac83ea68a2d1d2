// `--bus FILE` on a command line (firmware, drive_emulator): the bus file read
// and converted, its errors printed as the reader words them (file, line,
// key) and the program ending with a usage error (exit 2) before anything is
// opened; then the options the file decides refused, naming both.
#pragma once

#include <cmath>
#include <cstdio>
#include <string>

#include "cli.hpp"
#include "osftde/sim/bus_file.hpp"

namespace osftde::cli {

struct LoadedBus {
  sim::BusFile file;
  sim::RobotJointMap map;
  hal::canopen::MasterConfig master{};  // filled when asked for (the firmware)
  std::string from;                     // "--bus FILE", for the programs' own messages
};

// `period`: the value of --period if the command line gave one (else < 0).
inline LoadedBus load_bus_file(const std::string& path, const CLI::App& app, double period, bool master_config) {
  const sim::Expected<sim::BusFile> file = sim::read_bus_file(path);
  sim::Expected<sim::RobotJointMap> map;
  sim::Expected<hal::canopen::MasterConfig> mc;
  if (file) map = sim::to_robot_joint_map(file.value);
  if (file && map && master_config) mc = sim::to_master_config(file.value);
  std::string error = !file ? file.error : !map ? map.error : mc.error;
  if (!error.empty()) {
    while (!error.empty() && error.back() == '\n') error.pop_back();
    std::fprintf(stderr, "%s\n", error.c_str());
    throw CLI::RuntimeError(kUsageError);
  }
  LoadedBus b{file.value, map.value, mc.value, "--bus " + path};
  for (const char* name : {"--split", "--node-base"})
    if (app.count(name) > 0) usage_error(name, "contradicts " + b.from + ": the file sets each node's bus and node id");
  if (period >= 0 && std::llround(period * 1e9) != std::llround(b.file.master.sync_period * 1e9)) {
    char why[160];
    std::snprintf(why, sizeof why, "%g s contradicts %s: its master.sync_period is %g s", period, b.from.c_str(),
                  b.file.master.sync_period);
    usage_error("--period", why);
  }
  return b;
}

}  // namespace osftde::cli
