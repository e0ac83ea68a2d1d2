// urdf_tool: URDF in and out for the firmware's models (docs/urdf.md).
//   urdf_tool import <file.urdf> --name NAME [--base L] [--tip L] [--max-dof 12] --out header.hpp
//   urdf_tool export --model panda|paper_3dof_arm|planar_N [--prefix P] --out file.urdf
// Thin: argument wiring over osftde::urdf; errors go to stderr with exit code
// 1, a usage error (CLI11's message) with exit code 2.
#include <cstdio>
#include <string>

#include "cli.hpp"
#include "osftde/sim/urdf_model.hpp"

namespace {

// The command line, declared in one place.
struct Options {
  struct Import {
    std::string input, name, out;
    osftde::sim::UrdfImportOptions urdf;  // --base, --tip, --max-dof
  } import;
  struct Export {
    std::string model, prefix, out;
    bool prefix_given = false;  // (an empty --prefix is a prefix)
  } export_;
};

void declare_options(CLI::App& app, Options& o) {
  app.require_subcommand(1);
  CLI::App* im = app.add_subcommand("import", "a URDF chain to a firmware model header (SpatialChain<Scalar, N>)");
  im->add_option("file", o.import.input, "the URDF file")->required();
  im->add_option("--name", o.import.name, "the model's name in the header (a C++ identifier)")->required();
  im->add_option("--base", o.import.urdf.base_link, "the chain's first link (default: the root link)");
  im->add_option("--tip", o.import.urdf.tip_link, "the chain's last link (default: the single leaf)");
  im->add_option("--max-dof", o.import.urdf.max_dof, "most movable joints accepted (a longer chain is refused)")
      ->check(osftde::cli::Positive);
  im->add_option("--out", o.import.out, "the header to write")->required();
  CLI::App* ex = app.add_subcommand("export", "a built-in model as URDF");
  ex->add_option("--model", o.export_.model, "panda, paper_3dof_arm or planar_N (N = 2..12)")->required();
  ex->add_option_function<std::string>(
      "--prefix",
      [&o](const std::string& p) {
        o.export_.prefix = p;
        o.export_.prefix_given = true;
      },
      "prefix of the link and joint names (default: MODEL_)");
  ex->add_option("--out", o.export_.out, "the URDF file to write")->required();
}

int fail(const std::string& message) {
  std::fprintf(stderr, "urdf_tool: %s\n", message.c_str());
  return 1;
}

int run_import(const Options::Import& o) {
  const auto chain = osftde::sim::chain_from_urdf_file(o.input, o.urdf);
  if (!chain) return fail(chain.error);
  for (const auto& w : chain.value.warnings) std::fprintf(stderr, "urdf_tool: warning: %s\n", w.c_str());
  const auto header = osftde::sim::model_header_from_chain(chain.value, o.name);
  if (!header) return fail(header.error);
  if (std::string e = osftde::sim::write_text_file(o.out, header.value); !e.empty()) return fail(e);
  std::printf("urdf_tool: %s: %zu joints '%s' -> '%s', wrote %s\n", o.input.c_str(), chain.value.joints.size(),
              chain.value.base_link.c_str(), chain.value.tip_link.c_str(), o.out.c_str());
  return 0;
}

int run_export(const Options::Export& o) {
  const std::string prefix = o.prefix_given ? o.prefix : o.model + "_";
  const auto chain = osftde::sim::builtin_chain(o.model, prefix);
  if (!chain) return fail(chain.error);
  if (std::string e = osftde::sim::write_text_file(o.out, osftde::sim::urdf_from_chain(chain.value)); !e.empty())
    return fail(e);
  std::printf("urdf_tool: %s (%zu joints), wrote %s\n", o.model.c_str(), chain.value.joints.size(), o.out.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{"urdf_tool: URDF in and out for the firmware's models (docs/urdf.md)", "urdf_tool"};
  osftde::cli::conventions(app);
  declare_options(app, o);
  if (const int rc = osftde::cli::parse(app, argc, argv); rc >= 0) return rc;
  return app.got_subcommand("import") ? run_import(o.import) : run_export(o.export_);
}
