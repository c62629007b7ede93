// `canopy`: command-line runner for the Canopy samples: render, bake, and report (built with the tests).
#include <cstdio>

#include "commands.h"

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
        // A command's failure arrives here as CLI::RuntimeError (commands.h, setExitCode): app.exit returns
        // its code without printing.
        return app.exit(e);
    }
    return 0;
}
