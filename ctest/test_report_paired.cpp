// The paired headlines of `canopy report` (issue 26): a tool's per-repetition ratios summarised
// (bench::pairedRatios), printed (bench::pairedText / pairedFields), read back by the report's line
// parser (parseLine, pairedOf) and judged (Headline::verdict: PASS or MISS only when the whole
// spread lies on one side of the goal, else NOISE). The expected values are worked out by hand from
// the repetition times below, not taken from the code under test. And the device choice every
// host makes (host::choosePhysicalDevice): a name that is present is chosen, one that is absent
// fails, naming the devices there are.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

#include "bench_common.h"
#include "report_runs.h"
#include "report_sections.h"
#include "test_host.h"

using namespace canopy;

namespace {

// Five repetitions of two passes (ns): ratios 1.2, 1.1, 1.5, 1.3, 1.0 and one pair with a failed
// (non-positive) time, which does not count. Sorted: 1.0 1.1 1.2 1.3 1.5 -> median 1.2.
const std::vector<double> kNumerator{12, 11, 15, 13, 10, -1};
const std::vector<double> kDenominator{10, 10, 10, 10, 10, 10};

TEST(ReportPaired, SummaryOfTheRepetitions) {
    const bench::PairedRatios r = bench::pairedRatios(kNumerator, kDenominator);
    EXPECT_EQ(r.pairs, 5u);
    EXPECT_DOUBLE_EQ(r.median, 1.2);
    EXPECT_DOUBLE_EQ(r.min, 1.0);
    EXPECT_DOUBLE_EQ(r.max, 1.5);
    EXPECT_EQ(bench::pairedText(r), "1.200 (1.000-1.500, 5 pairs)");
}

TEST(ReportPaired, TheReportReadsTheSpreadBack) {
    const bench::PairedRatios r = bench::pairedRatios(kNumerator, kDenominator);
    const report::Record line =
        report::parseLine("tree leaves=4000 light_pass_vs_floor: " + bench::pairedText(r) + " light_pass_ms=3.5");
    const report::Paired p = report::pairedOf(line, "light_pass_vs_floor");
    EXPECT_DOUBLE_EQ(p.value, 1.2);
    EXPECT_DOUBLE_EQ(p.min, 1.0);
    EXPECT_DOUBLE_EQ(p.max, 1.5);
    EXPECT_EQ(p.pairs, 5);
    EXPECT_EQ(line.text("light_pass_ms"), "3.5");  // the fields after the spread are still read
    EXPECT_EQ(line.text("leaves"), "4000");
    const report::Record fields = report::parseLine("growth leaves=10 to=100 " + bench::pairedFields("ratio", r));
    const report::Paired q = report::pairedOf(fields, "ratio");
    EXPECT_DOUBLE_EQ(q.min, 1.0);
    EXPECT_DOUBLE_EQ(q.max, 1.5);
    EXPECT_EQ(q.pairs, 5);
    // A single value has no spread: its verdict is the plain comparison.
    const report::Paired single = report::pairedOf(report::parseLine("x: 0.046"), "x");
    EXPECT_DOUBLE_EQ(single.value, 0.046);
    EXPECT_EQ(single.pairs, 0);
}

std::string verdictOf(double median, double min, double max, int pairs, double goal, report::Better better) {
    static report::Goal g;
    g = {"figure", goal, better, "docs/x.md"};
    report::Headline h{"figure", &g};
    report::Paired p;
    p.value = median;
    p.min = min;
    p.max = max;
    p.pairs = pairs;
    h.setPaired(p);
    return h.verdict();
}

TEST(ReportPaired, VerdictOnlyWhenTheWholeSpreadIsOnOneSide) {
    using report::Better;
    EXPECT_EQ(verdictOf(1.2, 1.0, 1.5, 5, 1.25, Better::Lower), "NOISE");  // the goal inside 1.0-1.5
    EXPECT_EQ(verdictOf(1.2, 1.0, 1.5, 5, 1.5, Better::Lower), "PASS");    // max on the goal: at most
    EXPECT_EQ(verdictOf(1.2, 1.0, 1.5, 5, 0.99, Better::Lower), "MISS");
    EXPECT_EQ(verdictOf(3.2, 3.1, 3.6, 5, 3.0, Better::Higher), "PASS");
    EXPECT_EQ(verdictOf(3.2, 2.9, 3.6, 5, 3.0, Better::Higher), "NOISE");
    EXPECT_EQ(verdictOf(2.2, 2.1, 2.6, 5, 3.0, Better::Higher), "MISS");
    EXPECT_EQ(verdictOf(1.2, std::nan(""), std::nan(""), 0, 1.25, Better::Lower), "PASS");  // no spread: plain
}

TEST(ReportPaired, HeadlineTextCarriesTheSpread) {
    static const report::Goal g{"figure", 1.25, report::Better::Lower, "docs/x.md"};
    report::Headline h{"figure", &g};
    h.setPaired(report::pairedOf(report::parseLine("figure: 1.210 (1.170-1.300, 7 pairs)"), "figure"));
    EXPECT_EQ(h.valueText(), "1.210 (1.170-1.300, 7 pairs)");
    EXPECT_EQ(h.verdict(), "NOISE");
}

// The device choice, on the instance of the test host: lavapipe by name, and an absent name refused
// with the devices present listed.
TEST(DeviceChoice, NamedDeviceOrTheDevicesPresent) {
    CANOPY_REQUIRE_DEVICE();
    host::VulkanHost* h = test::testHost();
    const std::string present = h->deviceDescription();
    const std::string name = present.substr(0, present.find(' '));  // e.g. "llvmpipe"
    std::string error;
    const VkPhysicalDevice chosen = host::choosePhysicalDevice(h->instance(), true, name.c_str(), &error);
    EXPECT_EQ(chosen, h->physicalDevice()) << error;
    EXPECT_EQ(host::choosePhysicalDevice(h->instance(), true, "0", &error) != VK_NULL_HANDLE, true) << error;
    error.clear();
    EXPECT_EQ(host::choosePhysicalDevice(h->instance(), true, "no-such-gpu", &error), VK_NULL_HANDLE);
    EXPECT_NE(error.find("CANOPY_VK_DEVICE=no-such-gpu"), std::string::npos) << error;
    EXPECT_NE(error.find("devices present: 0: " + name), std::string::npos) << error;
}

}  // namespace
