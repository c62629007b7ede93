
TEST(HostIntegration, RefusesADumpItCannotWriteByName) {
    CANOPY_REQUIRE_DEVICE();
    const std::filesystem::path missing = test::processTempDir() / "no-such-folder" / "maps.bin";
    std::string stderrText;
    const int status =
        test::runCommand(CANOPY_HOST_INTEGRATION_PATH + std::string(" --dump-maps '") + missing.string() + "'", &stderrText);
    EXPECT_NE(status, 0);
    EXPECT_NE(stderrText.find("cannot write " + missing.string()), std::string::npos) << stderrText;
    EXPECT_FALSE(std::filesystem::exists(missing));
    EXPECT_NE(test::runCommand(CANOPY_HOST_INTEGRATION_PATH + std::string(" --no-such-option"), &stderrText), 0);
    EXPECT_NE(stderrText.find("usage"), std::string::npos) << stderrText;
}
