// `canopy report`: runs the measurement tools (canopy_bake_error, canopy_lighting_error,
// canopy_bench_light, canopy_bench_frame) as child processes, adds a growth sweep over the leaf
// count, and writes DIR/report.md with tables, gnuplot plots (DIR/*.png, data and scripts in
// DIR/data/) and every tool's raw output (DIR/raw/). Ends by printing the headline figures as
// `name: value` lines followed by PASS/MISS against the goals.
//
// The tools print one `kind key=value ...` line per measurement (and `name: value` for their
// headline ratios); this file only parses those lines, it measures nothing itself, so a number in
// the report is always what the tool printed. All ratios of one report come from the same run.
// Built only with the test suite (the tools are test-suite executables); their paths are compiled
// in by samples/canopy/runner.cmake and can be overridden with --tools-dir.
#include <sys/utsname.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "commands.h"

#ifndef CANOPY_REPORT_BAKE_ERROR
#define CANOPY_REPORT_BAKE_ERROR ""
#endif
#ifndef CANOPY_REPORT_LIGHTING_ERROR
#define CANOPY_REPORT_LIGHTING_ERROR ""
#endif
#ifndef CANOPY_REPORT_BENCH_LIGHT
#define CANOPY_REPORT_BENCH_LIGHT ""
#endif
#ifndef CANOPY_REPORT_BENCH_FRAME
#define CANOPY_REPORT_BENCH_FRAME ""
#endif

namespace {

namespace fs = std::filesystem;

struct ReportOptions {
    bool quick = false;
    std::string outDir = "docs/report";
    std::string toolsDir;   // overrides the compiled-in tool paths
    std::string gnuplot = "gnuplot";
};

// ---- parsing the tools' lines ------------------------------------------------------------------

// One output line: its leading word (e.g. "bake", "tree"; empty when the line starts with a
// key=value pair), its key=value fields, and `name: value` pairs stored as fields too.
struct Record {
    std::string kind;
    std::map<std::string, std::string> fields;

    bool has(const std::string& key) const { return fields.count(key) != 0; }
    std::string text(const std::string& key) const {
        auto it = fields.find(key);
        return it == fields.end() ? std::string() : it->second;
    }
    // NaN when absent or not a number (callers print NaN as "n/a").
    double number(const std::string& key) const {
        auto it = fields.find(key);
        if (it == fields.end()) return std::nan("");
        char* end = nullptr;
        const double v = std::strtod(it->second.c_str(), &end);
        return (end && *end == '\0' && !it->second.empty()) ? v : std::nan("");
    }
};

Record parseLine(const std::string& line) {
    Record r;
    std::istringstream words(line);
    std::vector<std::string> tokens;
    for (std::string w; words >> w;) tokens.push_back(w);
    for (size_t i = 0; i < tokens.size(); ++i) {
        const std::string& t = tokens[i];
        const size_t eq = t.find('=');
        if (eq != std::string::npos && eq > 0) {
            r.fields[t.substr(0, eq)] = t.substr(eq + 1);
        } else if (t.size() > 1 && t.back() == ':' && i + 1 < tokens.size()) {
            r.fields[t.substr(0, t.size() - 1)] = tokens[i + 1];
            ++i;
        } else if (i == 0) {
            r.kind = t;
        }
    }
    return r;
}

struct ToolRun {
    std::string name;      // file stem under raw/
    std::string command;   // as run (shown in the report)
    std::vector<Record> records;
    std::string device;    // the tool's `device:` line
    double wallSeconds = 0;
    int exitCode = 0;
    bool noDevice = false;
    bool ok() const { return exitCode == 0 && !noDevice; }

    std::vector<const Record*> select(const std::string& kind) const {
        std::vector<const Record*> out;
        for (const Record& r : records)
            if (r.kind == kind) out.push_back(&r);
        return out;
    }
};

std::string shellQuote(const std::string& s) {
    std::string out = "'";
    for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return out + "'";
}

// Runs `exe args`, stdout captured (and saved as raw/NAME.txt), stderr to raw/NAME.stderr.
ToolRun runTool(const std::string& name, const std::string& exe, const std::vector<std::string>& args,
                const fs::path& rawDir) {
    ToolRun run;
    run.name = name;
    run.command = fs::path(exe).filename().string();
    std::string shell = shellQuote(exe);
    for (const std::string& a : args) {
        shell += " " + shellQuote(a);
        run.command += " " + a;
    }
    const fs::path stderrPath = rawDir / (name + ".stderr");
    shell += " 2>" + shellQuote(stderrPath.string());
    std::fprintf(stderr, "canopy report: running %s\n", run.command.c_str());
    std::fflush(stderr);

    const auto t0 = std::chrono::steady_clock::now();
    std::string output;
    FILE* pipe = popen(shell.c_str(), "r");
    if (!pipe) {
        std::fprintf(stderr, "canopy report: error: cannot start %s\n", exe.c_str());
        run.exitCode = 127;
        return run;
    }
    char buffer[4096];
    for (size_t n; (n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0;) output.append(buffer, n);
    const int status = pclose(pipe);
    run.wallSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    run.exitCode = status == -1 ? 127 : (WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status));

    std::ofstream(rawDir / (name + ".txt")) << "# " << run.command << "\n" << output;
    std::istringstream lines(output);
    for (std::string line; std::getline(lines, line);) {
        if (line.rfind("CANOPY_NO_DEVICE", 0) == 0) run.noDevice = true;
        if (line.rfind("device: ", 0) == 0) {
            run.device = line.substr(8);
            continue;
        }
        run.records.push_back(parseLine(line));
    }
    if (run.exitCode != 0)
        std::fprintf(stderr, "canopy report: error: %s exited with status %d (stderr: %s)\n", run.command.c_str(),
                     run.exitCode, stderrPath.c_str());
    else
        std::fprintf(stderr, "canopy report:   done in %.1f s\n", run.wallSeconds);
    return run;
}

// ---- formatting -----------------------------------------------------------------------------------

// Never prints NaN/inf: a missing value is "n/a".
std::string fmt(double v, int significant = 3) {
    if (!std::isfinite(v)) return "n/a";
    char b[64];
    const double a = std::fabs(v);
    if (a != 0 && (a >= 1e6 || a < 1e-3)) std::snprintf(b, sizeof b, "%.*g", significant, v);
    else {
        // Fixed notation with `significant` digits (at least one decimal for small numbers).
        const int intDigits = a >= 1 ? int(std::floor(std::log10(a))) + 1 : 0;
        const int decimals = std::max(intDigits >= significant ? 0 : significant - intDigits, 0);
        std::snprintf(b, sizeof b, "%.*f", std::min(decimals, 6), v);
    }
    return b;
}
std::string fixed(double v, int decimals) {
    if (!std::isfinite(v)) return "n/a";
    char b[64];
    std::snprintf(b, sizeof b, "%.*f", decimals, v);
    return b;
}
std::string mib(double bytes) { return std::isfinite(bytes) ? fmt(bytes / (1024.0 * 1024.0)) : "n/a"; }
std::string integer(double v) { return std::isfinite(v) ? std::to_string(int64_t(std::llround(v))) : "n/a"; }
std::string leavesLabel(double n) {
    if (n >= 1e6 && std::fmod(n, 1e6) == 0) return integer(n / 1e6) + "M";
    if (n >= 1e3 && std::fmod(n, 1e3) == 0) return integer(n / 1e3) + "k";
    return integer(n);
}

std::string readFirstLine(const char* path) {
    std::ifstream f(path);
    std::string line;
    std::getline(f, line);
    return line;
}
std::string cpuModel() {
    std::ifstream f("/proc/cpuinfo");
    for (std::string line; std::getline(f, line);)
        if (line.rfind("model name", 0) == 0) {
            const size_t colon = line.find(':');
            return colon == std::string::npos ? line : line.substr(colon + 2);
        }
    return "unknown CPU";
}
std::string loadAverage() {
    std::istringstream s(readFirstLine("/proc/loadavg"));
    std::string a, b, c;
    s >> a >> b >> c;
    return a.empty() ? "n/a" : a + " " + b + " " + c;
}
std::string utcNow() {
    const std::time_t t = std::time(nullptr);
    char b[64];
    std::strftime(b, sizeof b, "%Y-%m-%d %H:%M UTC", std::gmtime(&t));
    return b;
}

// ---- goals and headlines --------------------------------------------------------------------------

struct Headline {
    std::string name;
    double value = std::nan("");
    double goal = 0;          // PASS when value <= goal
    std::string measuredOn;   // where the value comes from
};

std::string verdict(const Headline& h) {
    if (!std::isfinite(h.value)) return "n/a";
    return h.value <= h.goal ? "PASS" : "MISS";
}

// The largest finite value (NaN if none).
double largestFinite(const std::vector<double>& values) {
    double w = std::nan("");
    for (double r : values)
        if (std::isfinite(r) && !(w >= r)) w = r;
    return w;
}

// Largest ratio time(10N)/time(N) over consecutive decades of the sweep (NaN if fewer than two
// points): the honest figure for "x10 leaves costs at most x10 time" is the worst decade.
struct Growth {
    std::vector<std::pair<double, double>> points;   // leaves, time
    // Where the tool measured the decades side by side (canopy_bench_light --growth: every count timed
    // in each repetition, median of the per-repetition ratios), those ratios; empty otherwise.
    std::vector<double> paired;
    std::vector<double> ratios() const {
        std::vector<double> out;
        for (size_t i = 1; i < points.size(); ++i)
            out.push_back(points[i - 1].second > 0 ? points[i].second / points[i - 1].second : std::nan(""));
        return out;
    }
    double worst() const { return largestFinite(ratios()); }
    double worstPaired() const { return largestFinite(paired); }
};

// ---- gnuplot ------------------------------------------------------------------------------------------

struct Plotter {
    std::string gnuplot;
    std::string terminal;    // "pngcairo" / "png" / "svg"; empty = no gnuplot
    std::string extension;   // ".png" / ".svg"
    fs::path outDir, dataDir;
    std::vector<std::string> written, failed;

    bool detect() {
        for (const char* t : {"pngcairo", "png", "svg"}) {
            const std::string cmd = shellQuote(gnuplot) + " -e " + shellQuote(std::string("set terminal ") + t) + " >/dev/null 2>&1";
            if (std::system(cmd.c_str()) == 0) {
                terminal = t;
                extension = terminal == "svg" ? ".svg" : ".png";
                return true;
            }
        }
        return false;
    }
    // Writes data/NAME.gp with the common header + body and runs it; returns the image's file name
    // (relative to the report) or "" when it could not be drawn.
    std::string plot(const std::string& name, const std::string& body) {
        if (terminal.empty()) return "";
        const std::string image = name + extension;
        const fs::path script = dataDir / (name + ".gp");
        {
            std::ofstream gp(script);
            gp << "# Generated by `canopy report`; run from anywhere: gnuplot " << name << ".gp\n";
            gp << "set terminal " << terminal << " size 880,600" << (terminal == "svg" ? "" : " font 'sans,11'") << "\n";
            gp << "set output '" << (outDir / image).string() << "'\n";
            gp << "set datafile separator whitespace\nset grid\nset key top left\n";
            gp << body;
        }
        const std::string cmd = shellQuote(gnuplot) + " " + shellQuote(script.string()) + " 2>" +
                                shellQuote((dataDir / (name + ".gnuplot-log")).string());
        if (std::system(cmd.c_str()) != 0) {
            failed.push_back(name);
            std::fprintf(stderr, "canopy report: warning: gnuplot failed on %s (log: %s.gnuplot-log)\n",
                         script.c_str(), (dataDir / name).c_str());
            return "";
        }
        fs::remove(dataDir / (name + ".gnuplot-log"));
        written.push_back(image);
        return image;
    }
    std::string data(const std::string& name) const { return "'" + (dataDir / (name + ".dat")).string() + "'"; }
};

// ---- the sweeps -------------------------------------------------------------------------------------

struct Sweep {
    // Main measurements (default tree, 4000 leaves).
    std::vector<std::string> bakeError, lightingError, benchLight, benchFrame;
    // Growth: leaves, and the per-leaf-count arguments.
    std::vector<uint32_t> growthLeaves;
    std::string growthBakeFace, growthLightMap, growthFrameSize;
    std::string growthRepsBake, growthRepsLight, growthRepsLightPaired, growthRepsFrame;
    uint32_t headlineMap = 1024;   // light_pass_vs_depth_pass is read at this map size
};

Sweep makeSweep(bool quick) {
    Sweep s;
    if (quick) {
        s.bakeError = {"--sizes", "64,128,256", "--supersample-at", "128", "--reference", "1024", "--reps", "1"};
        s.lightingError = {"--sizes", "128,256", "--points-per-leaf", "1", "--reps", "1"};
        s.benchLight = {"--sizes", "256,512", "--reps", "3", "--warmup", "1"};
        s.benchFrame = {"--sizes", "320x180", "--reps", "3", "--frames", "1", "--light-map-size", "512",
                        "--shadow-map-size", "512"};
        s.growthLeaves = {1000, 10000};
        s.growthBakeFace = "256";
        s.growthLightMap = "512";
        s.growthFrameSize = "320x180";
        s.growthRepsBake = "1";
        s.growthRepsLight = "2";
        s.growthRepsLightPaired = "2";
        s.growthRepsFrame = "2";
        s.headlineMap = 512;
    } else {
        s.bakeError = {"--sizes", "64,128,256,512,1024,2048", "--supersample-at", "256,1024", "--reference", "8192",
                       "--reps", "3"};
        s.lightingError = {"--sizes", "256,512,1024,2048", "--reps", "3"};
        s.benchLight = {"--sizes", "256,512,1024,2048", "--reps", "15", "--warmup", "2"};
        s.benchFrame = {"--sizes", "1280x720,640x360", "--reps", "15", "--frames", "3"};
        s.growthLeaves = {1000, 10000, 100000, 1000000};
        s.growthBakeFace = "512";
        s.growthLightMap = "1024";
        s.growthFrameSize = "640x360";
        s.growthRepsBake = "3";
        s.growthRepsLight = "5";
        s.growthRepsLightPaired = "9";
        s.growthRepsFrame = "3";
        s.headlineMap = 1024;
    }
    return s;
}

struct Tools {
    std::string bakeError, lightingError, benchLight, benchFrame;
};

bool locateTools(const ReportOptions& o, Tools* out) {
    auto pick = [&](const char* compiled, const char* name) {
        if (!o.toolsDir.empty()) return (fs::path(o.toolsDir) / name).string();
        return std::string(compiled);
    };
    out->bakeError = pick(CANOPY_REPORT_BAKE_ERROR, "canopy_bake_error");
    out->lightingError = pick(CANOPY_REPORT_LIGHTING_ERROR, "canopy_lighting_error");
    out->benchLight = pick(CANOPY_REPORT_BENCH_LIGHT, "canopy_bench_light");
    out->benchFrame = pick(CANOPY_REPORT_BENCH_FRAME, "canopy_bench_frame");
    bool ok = true;
    const std::pair<const std::string*, const char*> all[] = {{&out->bakeError, "canopy_bake_error"},
                                                              {&out->lightingError, "canopy_lighting_error"},
                                                              {&out->benchLight, "canopy_bench_light"},
                                                              {&out->benchFrame, "canopy_bench_frame"}};
    for (const auto& [path, name] : all) {
        if (path->empty() || access(path->c_str(), X_OK) != 0) {
            std::fprintf(stderr,
                         "canopy report: error: measurement tool %s not found%s%s (it is built with the test suite: "
                         "configure with -DCANOPY_BUILD_TESTS=ON and build it, or pass --tools-dir DIR)\n",
                         name, path->empty() ? "" : " at ", path->c_str());
            ok = false;
        }
    }
    return ok;
}

// ---- report -------------------------------------------------------------------------------------------

int runReport(const ReportOptions& o) {
    const auto start = std::chrono::steady_clock::now();
    Tools tools;
    if (!locateTools(o, &tools)) return 1;

    const fs::path outDir = fs::absolute(o.outDir);
    std::error_code ec;
    if (fs::exists(outDir, ec) && !fs::is_directory(outDir, ec)) {
        std::fprintf(stderr, "canopy report: error: -o %s exists and is not a directory\n", o.outDir.c_str());
        return 1;
    }
    const fs::path rawDir = outDir / "raw", dataDir = outDir / "data";
    fs::create_directories(rawDir, ec);
    if (!ec) fs::create_directories(dataDir, ec);
    if (ec) {
        std::fprintf(stderr, "canopy report: error: cannot create %s: %s\n", o.outDir.c_str(), ec.message().c_str());
        return 1;
    }

    const Sweep sweep = makeSweep(o.quick);
    const std::string loadBefore = loadAverage();
    std::vector<ToolRun> runs;   // every run, in order (for the commands table)

    auto add = [&](ToolRun run) -> const ToolRun& {
        runs.push_back(std::move(run));
        return runs.back();
    };

    // Main measurements.
    const ToolRun bake = add(runTool("bake_error", tools.bakeError, sweep.bakeError, rawDir));
    if (bake.noDevice) {
        std::printf("CANOPY_NO_DEVICE: the measurement tools found no Vulkan device\n");
        return 1;
    }
    const ToolRun lighting = add(runTool("lighting_error", tools.lightingError, sweep.lightingError, rawDir));
    std::vector<std::string> benchLightArgs = {"--leaves", "4000"};
    benchLightArgs.insert(benchLightArgs.end(), sweep.benchLight.begin(), sweep.benchLight.end());
    const ToolRun light = add(runTool("bench_light", tools.benchLight, benchLightArgs, rawDir));
    const ToolRun frame = add(runTool("bench_frame", tools.benchFrame, sweep.benchFrame, rawDir));

    // Growth sweep: one bake per leaf count (the --reference 16 bake is only there because the tool
    // always makes one; its errors are ignored here), one light-pass run over all counts, one frame
    // run per count.
    std::string leavesList;
    for (uint32_t n : sweep.growthLeaves) leavesList += (leavesList.empty() ? "" : ",") + std::to_string(n);
    std::vector<ToolRun> growthBake, growthFrame;
    for (uint32_t n : sweep.growthLeaves)
        growthBake.push_back(add(runTool("growth_bake_" + std::to_string(n), tools.bakeError,
                                         {"--leaves", std::to_string(n), "--sizes", sweep.growthBakeFace,
                                          "--supersample-at", "16", "--reference", "16", "--reps", sweep.growthRepsBake},
                                         rawDir)));
    const ToolRun growthLight = add(runTool("growth_light", tools.benchLight,
                                            {"--leaves", leavesList, "--sizes", sweep.growthLightMap, "--reps",
                                             sweep.growthRepsLight, "--warmup", "1"},
                                            rawDir));
    const ToolRun growthLightPaired = add(runTool("growth_light_paired", tools.benchLight,
                                                  {"--growth", "--leaves", leavesList, "--sizes", sweep.growthLightMap,
                                                   "--reps", sweep.growthRepsLightPaired, "--warmup", "1"},
                                                  rawDir));
    for (uint32_t n : sweep.growthLeaves)
        growthFrame.push_back(add(runTool("growth_frame_" + std::to_string(n), tools.benchFrame,
                                          {"--leaves", std::to_string(n), "--sizes", sweep.growthFrameSize, "--reps",
                                           sweep.growthRepsFrame, "--frames", "1"},
                                          rawDir)));
    const std::string loadAfter = loadAverage();

    // ---- collect ----
    std::string device;
    for (const ToolRun& r : runs)
        if (!r.device.empty()) {
            device = r.device;
            break;
        }

    Plotter plotter;
    plotter.gnuplot = o.gnuplot;
    plotter.outDir = outDir;
    plotter.dataDir = dataDir;
    const bool haveGnuplot = plotter.detect();
    if (!haveGnuplot)
        std::fprintf(stderr, "canopy report: warning: '%s' not found or has no png/svg terminal: no plots "
                             "(Debian: apt install gnuplot-nox)\n", o.gnuplot.c_str());

    std::ostringstream md;
    const double totalSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

    // Headlines.
    std::vector<Headline> headlines;
    {
        Headline h{"light_pass_vs_depth_pass", std::nan(""), 1.25, ""};
        const Record* pick = nullptr;
        for (const Record* r : light.select("tree"))
            if (r->number("map") == sweep.headlineMap) pick = r;
        if (pick) {
            h.value = pick->number("light_pass_vs_depth_pass");
            h.measuredOn = "canopy_bench_light, default tree (" + pick->text("leaves") + " leaves), map " + pick->text("map");
        }
        headlines.push_back(h);
    }
    {
        Headline h{"lit_frame_vs_shadowmap_frame", std::nan(""), 1.10, ""};
        for (const Record& r : frame.records)
            if (r.has("lit_frame_vs_shadowmap_frame")) {
                h.value = r.number("lit_frame_vs_shadowmap_frame");
                h.measuredOn = "canopy_bench_frame, default tree, " + r.text("size");
                break;   // the first (largest) size
            }
        headlines.push_back(h);
    }
    {
        Headline h{"bake_count_vs_copy", std::nan(""), 2.0, ""};
        const auto rows = bake.select("bake");
        for (const Record& r : bake.records)
            if (r.has("bake_count_vs_copy")) h.value = r.number("bake_count_vs_copy");
        if (!rows.empty()) h.measuredOn = "canopy_bake_error, default tree, face " + rows.back()->text("face");
        headlines.push_back(h);
    }
    Growth bakeGrowth, bakeWallGrowth, lightGrowth, depthGrowth, frameGrowth, shadingGrowth;
    std::vector<double> bakeMemory, lightMemory;
    for (size_t i = 0; i < sweep.growthLeaves.size(); ++i) {
        const double n = sweep.growthLeaves[i];
        const auto rows = growthBake[i].select("bake");
        double mem = std::nan("");
        for (const Record* m : growthBake[i].select("bake_memory")) mem = m->number("bytes");
        bakeMemory.push_back(mem);
        if (!rows.empty()) {
            bakeGrowth.points.push_back({n, rows.back()->number("raster_ms") + rows.back()->number("count_ms")});
            bakeWallGrowth.points.push_back({n, rows.back()->number("wall_ms")});
        }
        double lightMem = std::nan("");
        for (const Record* r : growthLight.select("light_pass_memory"))
            if (r->number("leaves") == n) lightMem = r->number("bytes");
        lightMemory.push_back(lightMem);
        for (const Record* r : growthLight.select("tree"))
            if (r->number("leaves") == n) {
                lightGrowth.points.push_back({n, r->number("light_pass_ms")});
                depthGrowth.points.push_back({n, r->number("depth_pass_ms")});
            }
        for (const Record& r : growthFrame[i].records)
            if (r.text("config") == "canopy") {
                frameGrowth.points.push_back({n, r.number("frame_ms")});
                shadingGrowth.points.push_back({n, r.number("main_pass_ms")});
                break;
            }
    }
    for (const Record* r : growthLightPaired.select("growth")) lightGrowth.paired.push_back(r->number("ratio"));
    if (lightGrowth.paired.size() + 1 != lightGrowth.points.size()) lightGrowth.paired.clear();  // incomplete: fall back
    const std::string growthRange = leavesLabel(sweep.growthLeaves.front()) + "–" + leavesLabel(sweep.growthLeaves.back());
    headlines.push_back({"bake_time_growth_10x_leaves", bakeGrowth.worst(), 10.0,
                         "canopy_bake_error GPU raster+count, face " + sweep.growthBakeFace + ", worst decade of " + growthRange});
    headlines.push_back({"light_pass_growth_10x_leaves", lightGrowth.paired.empty() ? lightGrowth.worst() : lightGrowth.worstPaired(), 10.0,
                         "canopy_bench_light --growth (paired), map " + sweep.growthLightMap + ", worst decade of " +
                             growthRange});
    headlines.push_back({"frame_time_growth_10x_leaves", frameGrowth.worst(), 10.0,
                         "canopy_bench_frame Canopy frame, " + sweep.growthFrameSize + ", worst decade of " + growthRange});

    // ---- report.md ----
    struct utsname uts{};
    uname(&uts);
    const char* lpThreads = std::getenv("LP_NUM_THREADS");
    md << "# Canopy measurement report\n\n";
    md << "Generated by `canopy report" << (o.quick ? " --quick" : "") << "` on " << utcNow() << "; whole run "
       << fixed(totalSeconds, 0) << " s. " << (o.quick ? "**Quick sweep** (smoke test: few sizes, 1k/10k leaves only; "
                                                        "numbers are indicative)."
                                                      : "Full sweep (chosen to finish in < 10 min on lavapipe: "
                                                        "leaves 1k–1M, bake faces 64–2048, maps 256–2048).")
       << " How to read each table: [docs/reading-the-report.md](../reading-the-report.md).\n\n";
    md << "## Machine\n\n";
    md << "| | |\n|---|---|\n";
    md << "| device (driver) | " << (device.empty() ? "n/a" : device) << " |\n";
    md << "| CPU | " << cpuModel() << ", " << std::thread::hardware_concurrency() << " hardware threads |\n";
    md << "| OS | " << uts.sysname << " " << uts.release << " " << uts.machine << " |\n";
    md << "| LP_NUM_THREADS | " << (lpThreads ? lpThreads : "unset (lavapipe default)") << " |\n";
    md << "| load average (1/5/15 min) | before " << loadBefore << ", after " << loadAfter << " |\n\n";
    md << "GPU times are timestamp queries (median or best of the repetitions, as each tool says); on a CPU "
          "device shared with other work they are noisy (±2× between runs is usual on a loaded 2-core host). "
          "Ratios compare two passes measured side by side in the same process, interleaved, and are far more "
          "stable than the times.\n\n";

    md << "## Headlines\n\n";
    md << "| figure | value | goal (lavapipe) | verdict | measured on |\n|---|---|---|---|---|\n";
    for (const Headline& h : headlines)
        md << "| `" << h.name << "` | " << fixed(h.value, 3) << " | ≤ " << fmt(h.goal) << " | **" << verdict(h) << "** | "
           << h.measuredOn << " |\n";
    md << "\nWhat each figure costs and, where one misses, what limits it (profiles and variants): the light pass and the "
          "frame in [docs/lighting.md](../lighting.md), the count pass in [docs/bake.md](../bake.md), the growth "
          "statistics in [docs/reading-the-report.md](../reading-the-report.md).\n\n";

    // Bake error vs time.
    md << "## Bake: error against run time\n\n";
    md << "`" << bake.command << "` — default tree; errors are relative L1 over leaves and both sides against the "
          "reference bake";
    for (const Record* r : bake.select("reference"))
        md << " (face " << r->text("face") << ", " << r->text("leaves") << " leaves, " << fmt(r->number("wall_ms")) << " ms wall)";
    md << ". GPU = raster (six ID views) + count pass.\n\n";
    md << "| N | s | face | visible area L1 | Eq. 3 L1 | raster ms | count ms | GPU ms | copy ms | count/copy | wall ms |\n";
    md << "|---|---|---|---|---|---|---|---|---|---|---|\n";
    {
        std::ofstream dat(dataDir / "bake_pareto.dat");
        dat << "# face gpu_ms wall_ms area_l1 ambient_l1 N s (rows by face: the plot's line joins growing faces)\n";
        std::vector<const Record*> rows = bake.select("bake");
        std::stable_sort(rows.begin(), rows.end(),
                         [](const Record* a, const Record* b) { return a->number("face") < b->number("face"); });
        for (const Record* r : rows) {
            const double gpu = r->number("raster_ms") + r->number("count_ms");
            md << "| " << r->text("N") << " | " << r->text("s") << " | " << r->text("face") << " | "
               << fmt(r->number("area_l1")) << " | " << fmt(r->number("ambient_l1")) << " | " << fmt(r->number("raster_ms"))
               << " | " << fmt(r->number("count_ms")) << " | " << fmt(gpu) << " | " << fmt(r->number("copy_ms")) << " | "
               << fmt(r->number("count_vs_copy")) << " | " << fmt(r->number("wall_ms")) << " |\n";
            dat << r->text("face") << " " << gpu << " " << r->text("wall_ms") << " " << r->text("area_l1") << " "
                << r->text("ambient_l1") << " " << r->text("N") << " " << r->text("s") << "\n";
        }
    }
    const std::string bakePlot = plotter.plot(
        "bake_pareto",
        "set title 'Bake: error against GPU time (default tree; labels N x s)'\nset logscale xy\n"
        "set xlabel 'GPU time per bake, raster + count (ms)'\nset ylabel 'relative L1 error'\n"
        "plot " + plotter.data("bake_pareto") + " using 2:4 with linespoints pt 7 title 'visible area', \\\n"
        "     '' using 2:5 with linespoints pt 5 title 'Eq. 3 ambient', \\\n"
        "     '' using 2:4:($7 == 1 ? sprintf('%dx%d', $6, $7) : '') with labels offset 0,0.9 font ',9' notitle, \\\n"
        "     '' using 2:5:($7 != 1 ? sprintf('%dx%d', $6, $7) : '') with labels offset 0,-0.9 font ',9' tc rgb 'gray30' notitle\n");
    if (!bakePlot.empty()) md << "\n![bake error against GPU time](" << bakePlot << ")\n";
    md << "\n";

    // Light map error vs time.
    // The light-pass time canopy_lighting_error printed with the model rows of that map size.
    const auto lightPassMsAt = [&](const std::string& map) {
        for (const Record& m : lighting.records)
            if (m.has("model") && m.text("map") == map) return m.number("light_pass_ms");
        return std::nan("");
    };
    md << "## Light map: self-shadow error against light-pass time\n\n";
    md << "`" << lighting.command << "` — both models against the exact ray cast (CPU reference); "
          "leaves in front and light (transmittance) errors.\n\n";
    md << "| map | light pass ms | model | leaves in front MAE | RMS | p95 | light MAE | RMS | p95 |\n";
    md << "|---|---|---|---|---|---|---|---|---|\n";
    {
        std::ofstream dat(dataDir / "light_pareto.dat");
        for (const char* model : {"eq4", "transmittance"}) {
            dat << "# model " << model << ": map light_pass_ms light_mae leaves_mae\n";
            for (const Record& r : lighting.records) {
                if (r.text("model") != model) continue;
                md << "| " << r.text("map") << " | " << fmt(r.number("light_pass_ms")) << " | "
                   << (std::string(model) == "eq4" ? "Eq. 4 (paper)" : "transmittance") << " | "
                   << fmt(r.number("leaves_mae")) << " | " << fmt(r.number("leaves_rms")) << " | "
                   << fmt(r.number("leaves_p95")) << " | " << fmt(r.number("light_mae")) << " | "
                   << fmt(r.number("light_rms")) << " | " << fmt(r.number("light_p95")) << " |\n";
                dat << r.text("map") << " " << r.text("light_pass_ms") << " " << r.text("light_mae") << " "
                    << r.text("leaves_mae") << "\n";
            }
            dat << "\n\n";
        }
        // Third block: the receiver term on the ground (visibility MAE), same maps and times.
        dat << "# receivers ground: map light_pass_ms visibility_mae\n";
        for (const Record& r : lighting.records)
            if (r.text("receivers") == "ground" && r.has("points"))
                dat << r.text("map") << " " << fmt(lightPassMsAt(r.text("map")), 6) << " " << r.text("visibility_mae") << "\n";
        dat << "\n\n";
    }
    const std::string lightPlot = plotter.plot(
        "light_pareto",
        "set title 'Light map: shadow error against light-pass time (default tree)'\nset logscale xy\n"
        "set key bottom left\n"
        "set xlabel 'light pass GPU time (ms)'\nset ylabel 'MAE against the exact ray cast'\n"
        "plot " + plotter.data("light_pareto") + " index 0 using 2:3 with linespoints pt 7 title 'leaves, Eq. 4 (paper)', \\\n"
        "     '' index 1 using 2:3 with linespoints pt 5 title 'leaves, transmittance', \\\n"
        "     '' index 2 using 2:3 with linespoints pt 9 title 'ground receivers', \\\n"
        "     '' index 1 using 2:3:(sprintf('%d', $1)) with labels offset 0,1 font ',9' notitle\n");
    if (!lightPlot.empty()) md << "\n![light error against light-pass time](" << lightPlot << ")\n";
    md << "\n";

    // Receivers.
    md << "## Light map: receiver shadows against exact transmittance\n\n";
    md << "Same run. Ground: a grid on y = 0 under the crown's shadow; wood: random points on the trunk and branches "
          "(inside the crown). Canopy's receiver term (`canopyReceiverVisibility`, the scene's mean leaf transparency) "
          "against the exact transmittance, the product of the transparencies of every leaf on the ray to the light "
          "(CPU ray cast). \"shadowed\" counts the points whose exact transmittance is below 1.\n\n";
    md << "| map | light pass ms | receivers | points | shadowed | exact mean | visibility MAE | RMS | p95 |\n";
    md << "|---|---|---|---|---|---|---|---|---|\n";
    for (const Record& r : lighting.records) {
        if (!r.has("receivers") || !r.has("points")) continue;
        md << "| " << r.text("map") << " | " << fmt(lightPassMsAt(r.text("map"))) << " | " << r.text("receivers") << " | " << r.text("points")
           << " | " << r.text("shadowed") << " | " << fmt(r.number("exact_mean")) << " | " << fmt(r.number("visibility_mae"))
           << " | " << fmt(r.number("visibility_rms")) << " | " << fmt(r.number("visibility_p95")) << " |\n";
    }
    md << "\n";

    // Light pass vs depth pass.
    md << "## Light pass against a depth-only shadow pass\n\n";
    md << "`" << light.command << "` — same foliage, light matrix and map size; GPU timestamps.\n\n";
    md << "| leaves | triangles | map | light pass ms | depth pass ms | light_pass_vs_depth_pass |\n|---|---|---|---|---|---|\n";
    for (const Record* r : light.select("tree"))
        md << "| " << r->text("leaves") << " | " << r->text("triangles") << " | " << r->text("map") << " | "
           << fmt(r->number("light_pass_ms")) << " | " << fmt(r->number("depth_pass_ms")) << " | "
           << fixed(r->number("light_pass_vs_depth_pass"), 3) << " |\n";
    md << "\n";

    // Frame.
    md << "## Whole frame: Canopy against a standard shadow map\n\n";
    md << "`" << frame.command << "` — Canopy = light pass + main pass with Canopy shading; shadow map = depth pass + "
          "main pass with one shadow tap.\n\n";
    md << "| size | config | light pass ms | depth pass ms | main pass ms | frame ms |\n|---|---|---|---|---|---|\n";
    for (const Record& r : frame.records)
        if (r.has("config"))
            md << "| " << r.text("size") << " | " << r.text("config") << " | " << fmt(r.number("light_pass_ms")) << " | "
               << fmt(r.number("depth_pass_ms")) << " | " << fmt(r.number("main_pass_ms")) << " | "
               << fmt(r.number("frame_ms")) << " |\n";
    md << "\n";
    for (const Record& r : frame.records)
        if (r.has("lit_frame_vs_shadowmap_frame"))
            md << "* " << r.text("size") << ": `lit_frame_vs_shadowmap_frame` = "
               << fixed(r.number("lit_frame_vs_shadowmap_frame"), 3) << "\n";
    // A light pass that costs nothing means the renderer reused the light map (static light): say so,
    // the ratio then compares shading only, not the light pass against the depth pass.
    for (const Record& r : frame.records)
        if (r.text("config") == "canopy" && r.number("light_pass_ms") < 0.01 * r.number("frame_ms")) {
            md << "\n**Note:** the Canopy frames above spent " << fmt(r.number("light_pass_ms"))
               << " ms in the light pass: the renderer re-used the light map (the light does not move between "
                  "the timed frames), so this ratio compares shading plus a reused map against shading plus a "
                  "fresh depth pass. The cost of re-rendering the map is the light-pass table above.\n";
            break;
        }
    md << "\n";

    // Growth.
    md << "## Growth with the leaf count\n\n";
    md << "Procedural trees of " << growthRange << " leaves (trunk and branches included in the bake). Bake: `canopy_bake_error "
          "--sizes " << sweep.growthBakeFace << "` (GPU = raster + count; wall = one whole bake with its readback); light "
          "pass: `" << growthLight.command << "`; frame: `canopy_bench_frame --sizes " << sweep.growthFrameSize
       << "` (Canopy configuration; shading = its main pass, every surface lit with the light map). Memory is Canopy's own MemoryReport: what createBake allocated "
          "(bakeAllocatedMemory, at that face) and what the light pass needs at that map (queryLightPassMemory). "
          "A ratio near 10 per decade is linear; the verdicts are strict (×10.03 would be a MISS).\n\n";
    md << "| leaves | bake GPU ms | bake wall ms | bake memory MiB | light pass ms | depth pass ms | light pass memory MiB "
          "| Canopy shading (main pass) ms | Canopy frame ms |\n|---|---|---|---|---|---|---|---|---|\n";
    auto at = [](const Growth& g, double n) {
        for (const auto& [leaves, t] : g.points)
            if (leaves == n) return t;
        return std::nan("");
    };
    {
        std::ofstream dat(dataDir / "growth.dat");
        dat << "# leaves bake_gpu_ms bake_wall_ms light_pass_ms depth_pass_ms frame_ms\n";
        for (size_t i = 0; i < sweep.growthLeaves.size(); ++i) {
            const double n = sweep.growthLeaves[i];
            md << "| " << leavesLabel(n) << " | " << fmt(at(bakeGrowth, n)) << " | " << fmt(at(bakeWallGrowth, n)) << " | "
               << mib(bakeMemory[i]) << " | " << fmt(at(lightGrowth, n)) << " | " << fmt(at(depthGrowth, n)) << " | "
               << mib(lightMemory[i]) << " | " << fmt(at(shadingGrowth, n)) << " | " << fmt(at(frameGrowth, n)) << " |\n";
            auto num = [](double v) { return std::isfinite(v) ? fmt(v, 6) : std::string("NaN"); };
            dat << n << " " << num(at(bakeGrowth, n)) << " " << num(at(bakeWallGrowth, n)) << " " << num(at(lightGrowth, n))
                << " " << num(at(depthGrowth, n)) << " " << num(at(frameGrowth, n)) << "\n";
        }
    }
    md << "\nTime ratio per ×10 leaves (goal ≤ 10, i.e. at most linear):\n\n";
    md << "| step | bake GPU | bake wall | light pass | light pass, paired | depth pass | Canopy frame |\n"
          "|---|---|---|---|---|---|---|\n";
    {
        const auto b = bakeGrowth.ratios(), bw = bakeWallGrowth.ratios(), l = lightGrowth.ratios(), d = depthGrowth.ratios(),
                   f = frameGrowth.ratios();
        auto get = [](const std::vector<double>& v, size_t i) { return i < v.size() ? v[i] : std::nan(""); };
        for (size_t i = 1; i < sweep.growthLeaves.size(); ++i)
            md << "| " << leavesLabel(sweep.growthLeaves[i - 1]) << " → " << leavesLabel(sweep.growthLeaves[i]) << " | ×"
               << fmt(get(b, i - 1)) << " | ×" << fmt(get(bw, i - 1)) << " | ×" << fmt(get(l, i - 1)) << " | ×"
               << fmt(get(lightGrowth.paired, i - 1)) << " | ×" << fmt(get(d, i - 1)) << " | ×" << fmt(get(f, i - 1)) << " |\n";
    }
    md << "\nThe light pass's headline uses the paired column (`" << growthLightPaired.command
       << "`): every leaf count is timed in each repetition, back to back, and each decade's ratio is the median of the "
          "per-repetition ratios, as the other headline ratios are. The column before it divides medians taken over "
          "the sweep of the table above, one count after the other, so a slow stretch of the machine lands on one "
          "count only.\n";
    const std::string growthPlot = plotter.plot(
        "growth",
        "set title 'Time against leaf count (log-log)'\nset logscale xy\nset format x '10^{%L}'\n"
        "set xrange [" + std::to_string(sweep.growthLeaves.front() / 2) + ":" + std::to_string(sweep.growthLeaves.back() * 2) + "]\n"
        "set xlabel 'leaves'\nset ylabel 'time (ms)'\nset key bottom right\n"
        "set datafile missing 'NaN'\n"
        "plot " + plotter.data("growth") + " using 1:2 with linespoints pt 7 title 'bake GPU (raster + count)', \\\n"
        "     '' using 1:3 with linespoints pt 6 dt 2 title 'bake wall', \\\n"
        "     '' using 1:4 with linespoints pt 5 title 'light pass', \\\n"
        "     '' using 1:5 with linespoints pt 4 dt 2 title 'depth pass (reference)', \\\n"
        "     '' using 1:6 with linespoints pt 9 title 'Canopy frame', \\\n"
        "     [x=" + std::to_string(sweep.growthLeaves.front()) + ":" + std::to_string(sweep.growthLeaves.back()) +
            "] x * " + fmt((std::isfinite(at(lightGrowth, sweep.growthLeaves.front())) ? at(lightGrowth, sweep.growthLeaves.front()) : 1.0) /
                            sweep.growthLeaves.front(), 6) +
            " with lines dt 3 lc rgb 'gray40' title '∝ leaves (through first light-pass point)'\n");
    if (!growthPlot.empty()) md << "\n![time against leaf count](" << growthPlot << ")\n";
    md << "\n";

    // Sizes ×2.
    md << "## Cube and map size ×2\n\n";
    md << "Bake (default tree, s = 1 rows of the bake table) and light pass (default tree, the light-pass table): time "
          "against face / map size, and the ratio per doubling (pixels ×4).\n\n";
    md << "| bake face | GPU ms | × per doubling | | light map | light pass ms | × per doubling | depth pass ms | × per doubling |\n";
    md << "|---|---|---|---|---|---|---|---|---|\n";
    {
        std::vector<std::pair<double, double>> bakeSizes, lightSizes, depthSizes;
        for (const Record* r : bake.select("bake"))
            if (r->number("s") == 1) bakeSizes.push_back({r->number("face"), r->number("raster_ms") + r->number("count_ms")});
        for (const Record* r : light.select("tree")) {
            lightSizes.push_back({r->number("map"), r->number("light_pass_ms")});
            depthSizes.push_back({r->number("map"), r->number("depth_pass_ms")});
        }
        const size_t rows = std::max(bakeSizes.size(), lightSizes.size());
        std::ofstream bdat(dataDir / "sizes_bake.dat"), ldat(dataDir / "sizes_light.dat");
        bdat << "# face gpu_ms\n";
        ldat << "# map light_pass_ms depth_pass_ms\n";
        for (size_t i = 0; i < rows; ++i) {
            auto cell = [&](const std::vector<std::pair<double, double>>& v, bool withSize) {
                if (i >= v.size()) return std::string(withSize ? " | | " : " | ");
                const std::string ratio = i > 0 && v[i - 1].second > 0 ? "×" + fmt(v[i].second / v[i - 1].second) : "";
                return (withSize ? integer(v[i].first) + " | " : std::string()) + fmt(v[i].second) + " | " + ratio;
            };
            md << "| " << cell(bakeSizes, true) << " | | " << cell(lightSizes, true) << " | " << cell(depthSizes, false) << " |\n";
            if (i < bakeSizes.size()) bdat << bakeSizes[i].first << " " << bakeSizes[i].second << "\n";
            if (i < lightSizes.size()) ldat << lightSizes[i].first << " " << lightSizes[i].second << " " << depthSizes[i].second << "\n";
        }
    }
    const std::string sizesPlot = plotter.plot(
        "sizes",
        "set title 'Time against cube face / light map size (log-log, default tree)'\nset logscale xy\nset logscale x 2\n"
        "set xlabel 'face or map size (pixels per side)'\nset ylabel 'GPU time (ms)'\n"
        "plot " + plotter.data("sizes_bake") + " using 1:2 with linespoints pt 7 title 'bake (raster + count)', \\\n"
        "     " + plotter.data("sizes_light") + " using 1:2 with linespoints pt 5 title 'light pass', \\\n"
        "     '' using 1:3 with linespoints pt 4 dt 2 title 'depth pass'\n");
    if (!sizesPlot.empty()) md << "\n![time against size](" << sizesPlot << ")\n";
    md << "\n";

    // Commands.
    md << "## Commands run\n\n";
    md << "Raw output of each (stdout as `raw/NAME.txt`, stderr as `raw/NAME.stderr`); plot data and gnuplot "
          "scripts in `data/`.\n\n";
    md << "| raw | command | wall s | status |\n|---|---|---|---|\n";
    bool allOk = true;
    for (const ToolRun& r : runs) {
        md << "| " << r.name << " | `" << r.command << "` | " << fixed(r.wallSeconds, 1) << " | "
           << (r.ok() ? "ok" : "FAILED (" + std::to_string(r.exitCode) + ")") << " |\n";
        allOk = allOk && r.ok();
    }
    if (!haveGnuplot) md << "\nNo plots: gnuplot was not found (Debian: `apt install gnuplot-nox`).\n";
    if (!plotter.failed.empty()) md << "\nSome plots failed to draw; see `data/*.gnuplot-log`.\n";

    // Atomic write: a failed run never leaves a half-written report.md.
    const fs::path reportPath = outDir / "report.md", partial = outDir / ".report.md.partial";
    {
        std::ofstream out(partial);
        out << md.str();
        if (!out) {
            std::fprintf(stderr, "canopy report: error: cannot write %s\n", partial.c_str());
            return 1;
        }
    }
    fs::rename(partial, reportPath, ec);
    if (ec) {
        std::fprintf(stderr, "canopy report: error: cannot write %s: %s\n", reportPath.c_str(), ec.message().c_str());
        return 1;
    }

    // ---- headline lines ----
    std::printf("device: %s\n", device.empty() ? "n/a" : device.c_str());
    for (const Headline& h : headlines) std::printf("%s: %s\n", h.name.c_str(), fixed(h.value, 3).c_str());
    for (const Headline& h : headlines)
        std::printf("%s %s %s (goal <= %s on lavapipe)\n", verdict(h).c_str(), h.name.c_str(), fixed(h.value, 3).c_str(),
                    fmt(h.goal).c_str());
    std::printf("report: %s (%zu plots, %.0f s)\n", reportPath.c_str(), plotter.written.size(), totalSeconds);
    if (!allOk) std::fprintf(stderr, "canopy report: error: some measurements failed; see the Commands table in %s\n",
                             reportPath.c_str());
    return allOk ? 0 : 1;
}

}  // namespace

void addReportCommand(CLI::App& app) {
    auto options = std::make_shared<ReportOptions>();
    CLI::App* cmd = app.add_subcommand(
        "report", "Run the measurement sweeps (bake, light map, light pass, frame, growth with leaf count) and write "
                  "DIR/report.md with tables and gnuplot plots; prints the headline figures as name: value lines");
    cmd->add_flag("--quick", options->quick, "Small sweep (few sizes, 1k/10k leaves): < 3 min on 2 cores; checks form");
    cmd->add_option("-o,--output", options->outDir, "Output folder (created)")->capture_default_str();
    cmd->add_option("--tools-dir", options->toolsDir,
                    "Folder holding canopy_bake_error, canopy_lighting_error, canopy_bench_light, canopy_bench_frame "
                    "(default: where this build put them)");
    cmd->add_option("--gnuplot", options->gnuplot, "gnuplot executable")->capture_default_str();
    cmd->callback([options] { canopy::runner::setExitCode(runReport(*options)); });
}
