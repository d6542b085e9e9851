// A GoogleTest fixture that gives each test an empty folder of its own (the tests run as
// parallel processes) and removes it afterwards.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "tests/temp_files.h"

namespace surgym::testing {

class TempDirTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = temp_dir(prefix(), ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  // Names the folder apart per suite.
  virtual std::string prefix() const = 0;

  std::filesystem::path write_file(const std::string& name, const std::string& text) {
    const auto path = dir_ / name;
    std::ofstream(path, std::ios::binary) << text;
    return path;
  }
  std::filesystem::path dir_;
};

}  // namespace surgym::testing
