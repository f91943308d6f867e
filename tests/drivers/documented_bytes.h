#pragma once
// The vendors' documented telegrams and packets of tests/data/*-examples/*.tsv, as the protocol tests read them:
// one row per example, tab-separated: its name, its direction ("host->LMS", "servo->host", ...) and its bytes as
// transmitted in hex; lines starting with '#' are comments; further columns are annotations (each folder's
// README.md says where every example comes from).
#include <cstdint>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace tilam::test {

struct DocumentedBytes {
  std::string name;
  std::string direction;
  std::vector<std::uint8_t> bytes;
};

/// The rows of tests/data/`relative_path` (TILAM_DEVICE_EXAMPLES_DIR); a test failure when the file cannot be read.
inline std::vector<DocumentedBytes> readDocumentedBytes(const std::string& relative_path) {
  const std::string path = std::string(TILAM_DEVICE_EXAMPLES_DIR) + "/" + relative_path;
  std::ifstream in(path);
  EXPECT_TRUE(in) << "cannot read " << path;
  std::vector<DocumentedBytes> out;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    DocumentedBytes d;
    std::string hex;
    std::getline(fields, d.name, '\t');
    std::getline(fields, d.direction, '\t');
    std::getline(fields, hex, '\t');
    std::istringstream bytes(hex);
    std::string b;
    while (bytes >> b) d.bytes.push_back(static_cast<std::uint8_t>(std::stoul(b, nullptr, 16)));
    out.push_back(std::move(d));
  }
  return out;
}

}  // namespace tilam::test
