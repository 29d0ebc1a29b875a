// The fuzz target's regression inputs (tests/fuzz/regressions: the crashes
// `make fuzz` once found, and its seeds), replayed through the target, which
// is compiled into these suites; under the sanitizers in `make test-sanitize`.
#include <gtest/gtest.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);

TEST(FuzzRegressions, EveryInputRunsThroughTheTarget) {
  int count = 0;
  for (const auto& entry : std::filesystem::directory_iterator(QDMP_FUZZ_REGRESSIONS)) {
    if (!entry.is_regular_file()) continue;
    std::ifstream file(entry.path(), std::ios::binary);
    const std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
    EXPECT_EQ(LLVMFuzzerTestOneInput(bytes.data(), bytes.size()), 0) << entry.path();
    ++count;
  }
  EXPECT_GT(count, 0) << "no input in " << QDMP_FUZZ_REGRESSIONS;
}
