// Subcommands of the `canopy` runner. Each add*Command registers a subcommand on the app with its
// options and a callback; a callback reports its status through canopy::runner::setExitCode (CLI11
// callbacks return void). Messages go to stderr; an error names the file or option and the problem.
#pragma once

#include <CLI/CLI.hpp>

// `canopy render`: renders a scene (the embedded procedural tree or a glTF file) to PNG/EXR.
void addRenderCommand(CLI::App& app);
// `canopy animate`: the tree in the wind, PNG frames and an animated WebP preview (cmd_animate.cpp).
void addAnimateCommand(CLI::App& app);
// `canopy bake`: per-vertex ambient bake (cmd_bake.cpp).
void addBakeCommand(CLI::App& app);
// `canopy report`: runs the measurement sweeps, writes DIR/report.md + plots (cmd_report.cpp; built with the
// tests, registered when CANOPY_HAS_REPORT_COMMAND).
void addReportCommand(CLI::App& app);

namespace canopy::runner {
// A command's exit status, given at the end of its callback: a non-zero code leaves CLI::App::parse as
// CLI::RuntimeError(code), which main returns through app.exit (printing nothing: the command has said
// why). No global status: main depends on the commands, the commands on nothing of main's.
inline void setExitCode(int code) {
    if (code != 0) throw CLI::RuntimeError(code);
}
}  // namespace canopy::runner
