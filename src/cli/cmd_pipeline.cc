// travsim pipeline
#include "cli/cli_common.h"
#include "app/pipeline.h"

#include <iostream>
#include <memory>
#include <thread>

namespace travsim::cli {

void registerPipelineCommands(CLI::App& app) {
  struct Args {
    std::string config, out;
    std::optional<int> threads;
    bool print_default = false;
  };
  auto a = std::make_shared<Args>();
  CLI::App* p = app.add_subcommand(
      "pipeline", "The main job: campaigns, models, maps, paths, replays, comparison and renders for every robot");
  p->footer("Without --config: the built-in default (print it with --print-default-config). Finished stages are "
            "skipped on a re-run; campaigns resume. Writes DIR/report.md, DIR/report.html, DIR/summary.json.");
  p->add_option("--config", a->config, "JSON config (keys as in --print-default-config; missing keys keep defaults)");
  p->add_option("--threads", a->threads, "Worker threads for campaigns (default: all cores)")->check(CLI::Range(1, 256));
  p->add_flag("--print-default-config", a->print_default, "Print the default config and exit");
  p->add_option("-o,--output", a->out, "Output directory");
  p->callback([a] {
    app::PipelineConfig c = a->config.empty() ? app::defaultPipelineConfig() : app::loadPipelineConfig(a->config);
    c.threads = a->threads.value_or(a->config.empty() ? std::max(1u, std::thread::hardware_concurrency()) : c.threads);
    if (a->print_default) {
      std::cout << app::pipelineConfigJson(app::defaultPipelineConfig()) << "\n";
      return;
    }
    if (a->out.empty()) throw UsageError("pipeline: -o DIR is required");
    const std::string report = app::runPipeline(c, a->out, [](const std::string& line) { std::cerr << "pipeline: " << line << "\n"; });
    std::cout << "wrote " << report << "\n";
  });
}

}  // namespace travsim::cli
