#include "report_runs.h"

#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <sstream>

namespace canopy::report {

std::string Record::text(const std::string& key) const {
    auto it = fields.find(key);
    return it == fields.end() ? std::string() : it->second;
}

double Record::number(const std::string& key) const {
    auto it = fields.find(key);
    if (it == fields.end()) return std::nan("");
    char* end = nullptr;
    const double v = std::strtod(it->second.c_str(), &end);
    return (end && *end == '\0' && !it->second.empty()) ? v : std::nan("");
}

namespace {
// After `name: value`, a paired figure's spread "(MIN-MAX, N pairs)" (bench::pairedText) as three
// tokens from `at`; stored as the fields name_min, name_max and name_pairs, the names its key=value
// twin (bench::pairedFields) prints. False, nothing stored, when the tokens are not that form.
bool readSpread(const std::vector<std::string>& tokens, size_t at, const std::string& name, Record* r) {
    if (at + 2 >= tokens.size() || tokens[at + 2] != "pairs)") return false;
    const std::string& range = tokens[at];
    if (range.size() < 5 || range.front() != '(' || range.back() != ',') return false;
    const std::string inner = range.substr(1, range.size() - 2);
    char* end = nullptr;
    std::strtod(inner.c_str(), &end);
    if (!end || *end != '-') return false;
    const size_t dash = size_t(end - inner.c_str());
    r->fields[name + "_min"] = inner.substr(0, dash);
    r->fields[name + "_max"] = inner.substr(dash + 1);
    r->fields[name + "_pairs"] = tokens[at + 1];
    return true;
}
}  // namespace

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
            const std::string name = t.substr(0, t.size() - 1);
            r.fields[name] = tokens[i + 1];
            ++i;
            if (readSpread(tokens, i + 1, name, &r)) i += 3;
        } else if (i == 0) {
            r.kind = t;
        }
    }
    return r;
}

Paired pairedOf(const Record& r, const std::string& key) {
    Paired p;
    p.value = r.number(key);
    const double pairs = r.number(key + "_pairs");
    if (std::isfinite(pairs) && pairs >= 1) {
        p.min = r.number(key + "_min");
        p.max = r.number(key + "_max");
        p.pairs = int(pairs);
    }
    return p;
}

Paired pairedField(const ToolRun& run, const std::string& key) {
    for (const Record& r : run.records)
        if (r.has(key)) return pairedOf(r, key);
    return {};
}

std::vector<const Record*> ToolRun::select(const std::string& kind) const {
    std::vector<const Record*> out;
    for (const Record& r : records)
        if (r.kind == kind) out.push_back(&r);
    return out;
}

std::string shellQuote(const std::string& s) {
    std::string out = "'";
    for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return out + "'";
}

ToolRun runTool(const std::string& name, const std::string& exe, const std::vector<std::string>& args, const fs::path& rawDir) {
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

std::string fmt(double v, int significant) {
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
std::string datNumber(double v) { return std::isfinite(v) ? fmt(v, 6) : std::string("NaN"); }

double largestFinite(const std::vector<double>& values) {
    double w = std::nan("");
    for (double r : values)
        if (std::isfinite(r) && !(w >= r)) w = r;
    return w;
}

// ---- machine --------------------------------------------------------------------------------------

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
    std::ifstream f("/proc/loadavg");
    std::string a, b, c;
    f >> a >> b >> c;
    return a.empty() ? "n/a" : a + " " + b + " " + c;
}
std::string utcNow() {
    const std::time_t t = std::time(nullptr);
    char b[64];
    std::strftime(b, sizeof b, "%Y-%m-%d %H:%M UTC", std::gmtime(&t));
    return b;
}

// ---- gnuplot --------------------------------------------------------------------------------------

bool Plotter::detect() {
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

std::string Plotter::plot(const std::string& name, const std::string& body) {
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
        std::fprintf(stderr, "canopy report: warning: gnuplot failed on %s (log: %s.gnuplot-log)\n", script.c_str(),
                     (dataDir / name).c_str());
        return "";
    }
    fs::remove(dataDir / (name + ".gnuplot-log"));
    written.push_back(image);
    return image;
}

std::string Plotter::data(const std::string& name) const { return "'" + (dataDir / (name + ".dat")).string() + "'"; }

// ---- the sweep ------------------------------------------------------------------------------------

// The full sweep (chosen to finish in < 10 min on lavapipe) and the quick one (report_smoke: seconds),
// field by field: the full value first.
Sweep makeSweep(bool quick) {
    using Args = std::vector<std::string>;
    auto pick = [quick](auto full, auto small) { return quick ? small : full; };
    Sweep s;
    s.bakeError = pick(Args{"--sizes", "64,128,256,512,1024,2048", "--supersample-at", "256,1024", "--reference", "8192", "--reps", "8"},
                       Args{"--sizes", "64,128,256", "--supersample-at", "128", "--reference", "1024", "--reps", "1"});
    s.lightingError = pick(Args{"--sizes", "256,512,1024,2048", "--reps", "3"},
                           Args{"--sizes", "128,256", "--points-per-leaf", "1", "--reps", "1"});
    s.benchLight = pick(Args{"--sizes", "256,512,1024,2048", "--reps", "15", "--warmup", "2"},
                        Args{"--sizes", "256,512", "--reps", "3", "--warmup", "1"});
    s.benchFrame = pick(Args{"--sizes", "1280x720,640x360", "--reps", "15", "--frames", "3"},
                        Args{"--sizes", "320x180", "--reps", "3", "--frames", "1", "--light-map-size", "512", "--shadow-map-size", "512"});
    s.growthLeaves = pick(std::vector<uint32_t>{1000, 10000, 100000, 1000000}, std::vector<uint32_t>{1000, 10000});
    s.growthBakeFace = pick("512", "256");
    s.growthLightMap = pick("1024", "512");
    s.growthFrameSize = pick("640x360", "320x180");
    s.timingBakeFace = pick("2048", "256");
    s.growthRepsBake = pick("5", "1");
    s.growthRepsLight = pick("5", "2");
    s.growthRepsLightPaired = pick("9", "2");
    s.growthRepsFrame = pick("5", "2");
    s.headlineMap = pick(1024u, 512u);
    s.peerScenes = {"default", "birch", "forest"};
    s.peers = pick(Args{"--sizes", "512,1024,2048", "--reps", "5", "--warmup", "1", "--flicker-frames", "8"},
                   Args{"--sizes", "128,256", "--reps", "1", "--warmup", "1", "--points-per-leaf", "1", "--wood-points", "200",
                        "--shade-lookups", "16384", "--flicker-frames", "3"});
    s.peerHeadlineMap = pick(1024u, 256u);
    s.lodSettings = {{"default (full detail to 4 px leaves, light at the shading level)", {}},
                     {"shading to 12 px, light by its own texels (2)", {"--lod-full-px", "12", "--lod-light-own", "--lod-light-texels", "2"}},
                     {"shading to 8 px, light coarser below 4 texels", {"--lod-full-px", "8", "--lod-light-texels", "4"}}};
    if (quick) s.lodSettings.resize(1);
    s.lodTime = pick(Args{"--reps", "5", "--warmup", "1"},
                     Args{"--instances", "100", "--spacing", "12", "--leaves", "500", "--map", "256", "--size", "320x180", "--reps",
                          "2", "--warmup", "1"});
    // 100 trees 12 m apart reach beyond 30 m: the error headline has trees to read.
    s.lodErrors = pick(Args{"--errors"}, Args{"--errors", "--instances", "100", "--spacing", "12", "--leaves", "500", "--map", "256",
                                               "--size", "320x180", "--bin-trees", "1"});
    s.lodImages = pick(Args{}, Args{"--leaves", "500", "--map", "256", "--size", "320x180"});
    s.forestFigures = pick(Args{}, Args{"--quick"});
    s.forestTime = pick(Args{"--instances", "100,1000,10000", "--leaves", "2000", "--map", "1024", "--reps", "5", "--warmup", "1"},
                        Args{"--instances", "100,10000", "--leaves", "20", "--map", "64", "--reps", "1", "--warmup", "1"});
    // Kept to about a minute on 2 cores (the forest's render and ray cast, LOD off and on).
    s.forestRings = pick(Args{"--trees", "900", "--leaves", "1000", "--size", "480x270", "--stride", "2"},
                         Args{"--trees", "36", "--leaves", "200", "--size", "128x72", "--map", "256", "--outside", "5", "--height", "10",
                              "--lod", "on"});
    // The view and size, the tool's defaults (10,000 -> 100,000 trees of 1,000 leaves at 960x540):
    // 47 s on the idle 2-core machine with the main pass specialised before the driver (it was minutes);
    // quick: 9 -> 90 trees of one asset, 64^2 maps and 8^2-texel atlas cells.
    s.forestVista = pick(Args{"--trees", "10000", "--reps", "3"},
                         Args{"--trees", "9", "--leaves", "100", "--size", "160x90", "--reps", "1", "--outside", "5", "--height", "10",
                              "--look-in", "30", "--map", "64", "--impostor-cell", "8", "--assets", "1"});
    s.wind = pick(Args{"--leaves", "4000", "--map", "1024", "--reps", "7", "--frames", "24", "--bake-n", "256", "--rebake", "32,64,128"},
                  Args{"--leaves", "1000", "--map", "256", "--reps", "2", "--frames", "3", "--bake-n", "64", "--rebake", "32", "--size",
                       "160x120"});
    s.lightsFigures = pick(Args{}, Args{"--quick"});
    s.lightsMasks = pick(Args{"--only", "cost", "--masks"}, Args{"--quick", "--only", "cost", "--masks"});
    // docs/lights.md's figures: 4 frames of 0.25 degrees at 200x150 (the close-up: the front of the crown).
    s.flicker = pick(Args{"--frames", "4", "--width", "200", "--height", "150"},
                     Args{"--frames", "3", "--width", "100", "--height", "75", "--leaves", "1000", "--light-map-size", "256"});
    s.flickerCloseUp = s.flicker;
    s.flickerCloseUp.push_back("--close-up");
    // Temporal V (the headline's run): the same frames, measured after WARM_UP frames of the sun
    // turning towards them, so that every measured frame has a history (the steady state of a sequence).
    for (auto [plain, temporal] : {std::pair{&s.flicker, &s.flickerTemporal}, std::pair{&s.flickerCloseUp, &s.flickerTemporalCloseUp}}) {
        *temporal = *plain;
        temporal->insert(temporal->end(), {"--temporal", "--warm-up", quick ? "4" : "12"});
    }
    // The default tree with the splits (sky alone, sun alone), the other scenes complete only, smaller:
    // together about a minute on the 2-core machine (docs/picture.md has the large figures).
    // Every peer's V in the baseline's shading (--peers all); --quick: the depth map's alone, at a 512 map.
    s.pictures = {{"default", pick(Args{"--width", "160", "--height", "120", "--spp", "32", "--splits", "--flip", "--peers", "all"},
                                   Args{"--width", "48", "--height", "36", "--spp", "4", "--splits", "--bake-resolution", "64", "--flip",
                                        "--peers", "shadow_map_pcf", "--peer-map-size", "512"})}};
    if (!quick)
        for (const char* scene : {"birch", "quaternius", "forest"})
            s.pictures.push_back({scene, Args{"--width", "120", "--height", "90", "--spp", "16", "--flip", "--peers", "all"}});
    return s;
}

std::vector<const ToolRun*> Measurements::inOrder() const {
    std::vector<const ToolRun*> out{&bake, &lighting, &light, &frame};
    for (const ToolRun& r : growthBake) out.push_back(&r);
    out.push_back(&growthLight);
    out.push_back(&growthLightPaired);
    out.push_back(&growthFrame);
    for (const ToolRun& r : peers) out.push_back(&r);
    for (const ToolRun& r : lodTime) out.push_back(&r);
    for (const ToolRun& r : lodErrors) out.push_back(&r);
    out.push_back(&lodImages);
    out.push_back(&forestFigures);
    out.push_back(&forestTime);
    out.push_back(&forestRings);
    out.push_back(&forestGltfMemory);
    out.push_back(&forestVista);
    out.push_back(&wind);
    for (const ToolRun* r : {&lightsFigures, &lightsMasks, &flicker, &flickerCloseUp, &flickerTemporal, &flickerTemporalCloseUp})
        out.push_back(r);
    for (const ToolRun& r : pictures) out.push_back(&r);
    return out;
}

std::string Measurements::device() const {
    for (const ToolRun* r : inOrder())
        if (!r->device.empty()) return r->device;
    return "";
}

// ---- growth ---------------------------------------------------------------------------------------

std::vector<double> Growth::ratios() const {
    std::vector<double> out;
    for (size_t i = 1; i < points.size(); ++i)
        out.push_back(points[i - 1].second > 0 ? points[i].second / points[i - 1].second : std::nan(""));
    return out;
}

Paired Growth::worstPaired() const {
    Paired worst;
    for (const Paired& p : paired)
        if (std::isfinite(p.value) && !(worst.value >= p.value)) worst = p;
    return worst;
}

double Growth::at(double leaves) const {
    for (const auto& [n, t] : points)
        if (n == leaves) return t;
    return std::nan("");
}

GrowthData growthData(const Measurements& m, const Sweep& sweep) {
    GrowthData g;
    // Every count of the sweep; a run that is missing (--timing-only runs no growth bake) gives none.
    for (size_t i = 0; i < sweep.growthLeaves.size(); ++i) {
        const double n = sweep.growthLeaves[i];
        double memory = std::nan("");
        for (const ToolRun& bake : m.growthBake)
            for (const Record* r : bake.select("growth_bake"))
                if (r->number("leaves") == n) {
                    memory = r->number("bytes");
                    g.bake.points.push_back({n, r->number("gpu_ms")});
                    g.bakeWall.points.push_back({n, r->number("wall_ms")});
                }
        g.bakeMemory.push_back(memory);
        double lightMemory = std::nan("");
        for (const Record* r : m.growthLight.select("light_pass_memory"))
            if (r->number("leaves") == n) lightMemory = r->number("bytes");
        g.lightMemory.push_back(lightMemory);
        for (const Record* r : m.growthLight.select("tree"))
            if (r->number("leaves") == n) {
                g.light.points.push_back({n, r->number("light_pass_ms")});
                g.depth.points.push_back({n, r->number("depth_pass_ms")});
            }
        for (const Record* r : m.growthFrame.select("growth_frame"))
            if (r->number("leaves") == n) {
                g.frame.points.push_back({n, r->number("frame_ms")});
                g.shading.points.push_back({n, r->number("main_pass_ms")});
            }
    }
    for (const Record* r : m.growthLightPaired.select("growth")) g.light.paired.push_back(pairedOf(*r, "ratio"));
    if (g.light.paired.size() + 1 != sweep.growthLeaves.size()) g.light.paired.clear();  // incomplete: fall back
    for (const ToolRun& bake : m.growthBake)
        for (const Record* r : bake.select("growth")) g.bake.paired.push_back(pairedOf(*r, "ratio"));
    if (g.bake.paired.size() + 1 != sweep.growthLeaves.size()) g.bake.paired.clear();
    for (const Record* r : m.growthFrame.select("growth")) g.frame.paired.push_back(pairedOf(*r, "ratio"));
    if (g.frame.paired.size() + 1 != sweep.growthLeaves.size()) g.frame.paired.clear();
    return g;
}

}  // namespace canopy::report
