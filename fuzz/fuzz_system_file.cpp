// libFuzzer target: the system-file reader and the validation behind it. Every input must end
// in a parsed system or in one of the documented errors; anything else (another exception, a
// crash, a leak, undefined behaviour) is a bug.

#include <cstddef>
#include <cstdint>
#include <string>

#include "impactkit/core/io/system_file.hpp"
#include "impactkit/core/model/linear_lagrangian_system.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    auto description = impactkit::core::parseSystemFile(text, "fuzz.yaml");
    const impactkit::core::LinearLagrangianSystem system(std::move(description));
    (void)system.delassus();
  } catch (const impactkit::core::SystemFileError&) {
  } catch (const impactkit::core::ValidationError&) {
  }
  return 0;
}
