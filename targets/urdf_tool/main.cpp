// urdf_tool: URDF in and out for the firmware's models (docs/urdf.md).
//   urdf_tool import <file.urdf> --name NAME [--base L] [--tip L] [--max-dof 12] --out header.hpp
//   urdf_tool export --model panda|paper_3dof_arm|planar_N [--prefix P] --out file.urdf
// Thin: argument wiring over osftde::urdf; errors go to stderr with exit code 1.
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>

#include "osftde/sim/urdf_model.hpp"

namespace {
int usage() {
  std::fprintf(stderr,
               "usage: urdf_tool import <file.urdf> --name NAME [--base LINK] [--tip LINK] [--max-dof 12] --out header.hpp\n"
               "       urdf_tool export --model panda|paper_3dof_arm|planar_N (N=2..12) [--prefix P] --out file.urdf\n");
  return 2;
}
int fail(const std::string& message) {
  std::fprintf(stderr, "urdf_tool: %s\n", message.c_str());
  return 1;
}
}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) return usage();
  const std::string command = argv[1];
  std::string input;
  std::map<std::string, std::string> opt;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (a.rfind("--", 0) == 0) {
      if (i + 1 >= argc) return usage();
      opt[a.substr(2)] = argv[++i];
    } else if (input.empty()) {
      input = a;
    } else {
      return usage();
    }
  }
  if (opt.count("out") == 0) return usage();
  if (command == "import") {
    if (input.empty() || opt.count("name") == 0) return usage();
    osftde::sim::UrdfImportOptions o;
    o.base_link = opt["base"];
    o.tip_link = opt["tip"];
    if (opt.count("max-dof") != 0) o.max_dof = std::atoi(opt["max-dof"].c_str());
    const auto chain = osftde::sim::chain_from_urdf_file(input, o);
    if (!chain) return fail(chain.error);
    for (const auto& w : chain.value.warnings) std::fprintf(stderr, "urdf_tool: warning: %s\n", w.c_str());
    const auto header = osftde::sim::model_header_from_chain(chain.value, opt["name"]);
    if (!header) return fail(header.error);
    if (std::string e = osftde::sim::write_text_file(opt["out"], header.value); !e.empty()) return fail(e);
    std::printf("urdf_tool: %s: %zu joints '%s' -> '%s', wrote %s\n", input.c_str(), chain.value.joints.size(),
                chain.value.base_link.c_str(), chain.value.tip_link.c_str(), opt["out"].c_str());
    return 0;
  }
  if (command == "export") {
    if (!input.empty() || opt.count("model") == 0) return usage();
    const std::string prefix = opt.count("prefix") != 0 ? opt["prefix"] : opt["model"] + "_";
    const auto chain = osftde::sim::builtin_chain(opt["model"], prefix);
    if (!chain) return fail(chain.error);
    if (std::string e = osftde::sim::write_text_file(opt["out"], osftde::sim::urdf_from_chain(chain.value)); !e.empty())
      return fail(e);
    std::printf("urdf_tool: %s (%zu joints), wrote %s\n", opt["model"].c_str(), chain.value.joints.size(),
                opt["out"].c_str());
    return 0;
  }
  return usage();
}
