#define BOOST_TEST_MODULE analysis.atomic_file
#include <boost/test/unit_test.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "impactkit/analysis/atomic_file.hpp"

namespace fs = std::filesystem;

BOOST_AUTO_TEST_CASE(writes_replaces_and_leaves_no_temporary) {
  const fs::path dir = fs::temp_directory_path() / "impactkit_atomic_test" / "nested";
  fs::remove_all(dir.parent_path());
  const fs::path file = dir / "summary.json";
  impactkit::analysis::writeFileAtomically(file, "first");
  impactkit::analysis::writeFileAtomically(file, "second, longer content");
  std::ifstream in(file);
  std::stringstream text;
  text << in.rdbuf();
  BOOST_TEST(text.str() == "second, longer content");
  int entries = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    (void)e;
    ++entries;
  }
  BOOST_TEST(entries == 1);  // no leftover .tmp file
  fs::remove_all(dir.parent_path());
}

BOOST_AUTO_TEST_CASE(unwritable_target_throws_with_path) {
  const fs::path dir = fs::temp_directory_path() / "impactkit_atomic_test2";
  fs::create_directories(dir / "occupied");
  // The target is an existing non-empty directory: rename must fail, the error names the path.
  std::ofstream(dir / "occupied" / "x") << "x";
  try {
    impactkit::analysis::writeFileAtomically(dir / "occupied", "data");
    BOOST_ERROR("expected an error");
  } catch (const std::runtime_error& e) {
    BOOST_TEST(std::string(e.what()).find("occupied") != std::string::npos);
  }
  int entries = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    (void)e;
    ++entries;
  }
  BOOST_TEST(entries == 1);  // the temporary was removed
  fs::remove_all(dir);
}
