// `canopy`: command-line runner for the Canopy samples: render, bake, and report (built with the tests).
#include <cstdio>

#include "commands.h"

namespace canopy::runner {
namespace {
int gExitCode = 0;
}
void setExitCode(int code) { gExitCode = code; }
int exitCode() { return gExitCode; }
}  // namespace canopy::runner

int main(int argc, char** argv) {
    CLI::App app{"canopy — real-time foliage lighting from depth maps (Gumbau et al. 2008).\n"
                 "Renders scenes with Canopy or baseline shadow-map lighting, and bakes per-vertex ambient."};
    app.require_subcommand(1);
    app.set_help_all_flag("--help-all", "Print help for every subcommand");
    addRenderCommand(app);
    addBakeCommand(app);
    addAnimateCommand(app);
#ifdef CANOPY_HAS_REPORT_COMMAND  // runner.cmake: cmd_report.cpp is built with the tests
    addReportCommand(app);
#endif
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e);
    }
    return canopy::runner::exitCode();
}
