// gvio view DIR [--open] [--max-splats N]: (re)writes DIR/report.html from a run folder (or a
// `gvio bench` folder) without re-running, and prints its path (docs/report.md).
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "apps/commands.hpp"
#include "apps/run_common.hpp"
#include "gvio/report/html_report.hpp"

namespace gvio::cli {
namespace fs = std::filesystem;

void addView(CLI::App& app, ExitCode* rc) {
  auto* cmd = app.add_subcommand(
      "view", "write the HTML report (plots, 3D view) of a run or bench folder and print its path");
  struct Args {
    std::string dir;
    bool open = false;
    size_t max_splats = HtmlReportOptions{}.max_splats;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("dir", a->dir, "a `gvio run --out` or `gvio bench --out` folder")->required();
  cmd->add_flag("--open", a->open, "open it with xdg-open (when there is a desktop)");
  cmd->add_option("--max-splats", a->max_splats, "Gaussians of the map drawn in the 3D view")
      ->capture_default_str()
      ->check(CLI::Range(size_t(1), size_t(5000000)));
  cmd->callback([a, rc] {
    const fs::path dir(a->dir);
    if (!fs::is_directory(dir)) throw std::runtime_error(a->dir + ": not a folder");
    HtmlReportOptions opt;
    opt.web_dir = webDir();
    opt.max_splats = a->max_splats;
    const bool bench = !fs::exists(dir / "report.json") && fs::exists(dir / "runs.csv");
    const std::string path =
        bench ? writeBenchHtmlReport(a->dir, opt) : writeRunHtmlReport(a->dir, opt);
    std::printf("%s\n", path.c_str());
    if (a->open) {
      const std::string cmdline = "xdg-open '" + path + "' >/dev/null 2>&1 &";
      if (std::system("command -v xdg-open >/dev/null 2>&1") != 0 ||
          std::system(cmdline.c_str()) != 0)
        std::fprintf(stderr, "gvio view: no xdg-open here; open file://%s in a browser\n",
                     fs::absolute(path).c_str());
    }
    rc->value = 0;
  });
}

}  // namespace gvio::cli
