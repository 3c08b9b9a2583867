#include "common/config/config.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

namespace quadpips::config {
namespace {

std::string write_temp(const std::string& name, const std::string& text) {
  const auto dir = std::filesystem::temp_directory_path() / "quadpips_config_test";
  std::filesystem::create_directories(dir);
  const auto p = dir / name;
  std::ofstream(p) << text;
  return p.string();
}

// Loads `text` and reads it like a small module config would; returns the error message.
std::string error_of(const std::string& text) {
  const std::string path = write_temp("cfg.yaml", text);
  try {
    Node n = Node::load_file(path);
    n.expect_only({"rate_hz", "name", "gains", "mode", "enabled"});
    (void)n.get_double("rate_hz", 1.0, 1000.0);
    (void)n.get_string("name");
    (void)n.get_doubles("gains", 3, 0.0, 500.0);
    (void)n.get_enum_or("mode", "trot", {"trot", "walk"});
    (void)n.get_bool_or("enabled", true);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

const std::string kGood = "rate_hz: 50\nname: mpc\ngains: [1, 2, 3]\nmode: walk\nenabled: false\n";

TEST(Config, GoodFileLoads) { EXPECT_EQ(error_of(kGood), ""); }

TEST(Config, MissingKeyNamesFileLineAndKey) {
  const auto e = error_of("rate_hz: 50\ngains: [1, 2, 3]\n");
  EXPECT_NE(e.find("cfg.yaml:"), std::string::npos) << e;
  EXPECT_NE(e.find("key 'name'"), std::string::npos) << e;
  EXPECT_NE(e.find("missing required key"), std::string::npos) << e;
}

TEST(Config, WrongTypeSaysWhatWasExpected) {
  const auto e = error_of("rate_hz: fast\nname: mpc\ngains: [1, 2, 3]\n");
  EXPECT_NE(e.find("cfg.yaml:1:"), std::string::npos) << e;
  EXPECT_NE(e.find("key 'rate_hz'"), std::string::npos) << e;
  EXPECT_NE(e.find("expected a number in [1, 1000], got 'fast'"), std::string::npos) << e;
}

TEST(Config, OutOfRangeValue) {
  const auto e = error_of("rate_hz: 5000\nname: mpc\ngains: [1, 2, 3]\n");
  EXPECT_NE(e.find("key 'rate_hz'"), std::string::npos) << e;
  EXPECT_NE(e.find("got '5000'"), std::string::npos) << e;
}

TEST(Config, UnknownKeyNamesItsLine) {
  const auto e = error_of("rate_hz: 50\nname: mpc\ngains: [1, 2, 3]\nrate: 3\n");
  EXPECT_NE(e.find("cfg.yaml:4:"), std::string::npos) << e;
  EXPECT_NE(e.find("key 'rate': unknown key"), std::string::npos) << e;
}

TEST(Config, WrongSequenceLengthAndElement) {
  auto e = error_of("rate_hz: 50\nname: mpc\ngains: [1, 2]\n");
  EXPECT_NE(e.find("expected a sequence of 3 numbers, got 2"), std::string::npos) << e;
  e = error_of("rate_hz: 50\nname: mpc\ngains: [1, 2, -4]\n");
  EXPECT_NE(e.find("key 'gains[2]'"), std::string::npos) << e;
}

TEST(Config, BadEnumAndBool) {
  auto e = error_of(kGood + "");
  e = error_of("rate_hz: 50\nname: mpc\ngains: [1, 2, 3]\nmode: gallop\n");
  EXPECT_NE(e.find("expected one of: trot, walk, got 'gallop'"), std::string::npos) << e;
  e = error_of("rate_hz: 50\nname: mpc\ngains: [1, 2, 3]\nenabled: maybe\n");
  EXPECT_NE(e.find("expected true or false"), std::string::npos) << e;
}

TEST(Config, SyntaxErrorNamesLine) {
  const auto e = error_of("rate_hz: 50\nname: [mpc\n");
  EXPECT_NE(e.find("YAML syntax error"), std::string::npos) << e;
  EXPECT_NE(e.find("cfg.yaml:"), std::string::npos) << e;
}

TEST(Config, MissingFile) {
  try {
    Node::load_file("/nonexistent/quadpips.yaml");
    FAIL() << "expected an error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/quadpips.yaml: cannot open"), std::string::npos);
  }
}

// yaml-cpp keeps the first of two equal keys; a tunable set twice is an error naming both lines.
TEST(Config, DuplicateKeyNamesBothLines) {
  auto e = error_of("rate_hz: 50\nname: mpc\nrate_hz: 100\n");
  EXPECT_NE(e.find("cfg.yaml:3: key 'rate_hz': duplicate key (first at line 1)"), std::string::npos) << e;
  e = error_of("rate_hz: 50\nname: mpc\ngains: [1, 2, 3]\nmode: {a: 1, b: 2, a: 3}\n");
  EXPECT_NE(e.find("key 'mode.a': duplicate key"), std::string::npos) << e;
  try {
    (void)Node::load_string("faults:\n  - {kind: x, kind: y}\n", "stack.yaml");
    FAIL() << "expected an error";
  } catch (const ConfigError& err) {
    EXPECT_NE(std::string(err.what()).find("stack.yaml:2: key 'faults[0].kind': duplicate key"), std::string::npos) << err.what();
  }
}

TEST(Config, DirectoryIsNoFile) {
  const auto dir = std::filesystem::temp_directory_path() / "quadpips_config_test_dir.yaml";
  std::filesystem::create_directories(dir);
  try {
    Node::load_file(dir.string());
    FAIL() << "expected an error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(dir.string() + ": is a directory, expected a YAML file"), std::string::npos) << e.what();
  }
}

TEST(Config, NestedPathsAndResolve) {
  const std::string path = write_temp("nested.yaml", "camera:\n  pitch: 3.0\nurdf: robot.urdf\n");
  Node n = Node::load_file(path);
  try {
    (void)n.at("camera").get_double("pitch", -1.5708, 1.5708);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("nested.yaml:2: key 'camera.pitch'"), std::string::npos) << e.what();
  }
  EXPECT_EQ(resolve_path(n, n.get_string("urdf")),
            (std::filesystem::path(path).parent_path() / "robot.urdf").string());
}

}  // namespace
}  // namespace quadpips::config
