// Subcommands of the `canopy` runner. Each add*Command registers a subcommand on the app with its
// options and a callback; a callback reports failure through canopy::runner::setExitCode (CLI11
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
// Exit status of the process (0 unless a command set it).
void setExitCode(int code);
int exitCode();
}  // namespace canopy::runner
