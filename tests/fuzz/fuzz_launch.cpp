/// Fuzz target: launch::load_launch_file (tools/neuroservo/launcher.hpp), the parser of
/// `neuroservo launch` files, on arbitrary YAML. A bad file must give io::ConfigError.
#include <neuroservo/io/config.hpp>

#include "fuzz_support.hpp"
#include "launcher.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = neuroservo::fuzz::temp_file(data, size, "yaml");
  try {
    neuroservo::launch::load_launch_file(path);
  } catch (const neuroservo::io::ConfigError&) {
  } catch (const std::exception& e) {
    neuroservo::fuzz::finding(e);
  }
  return 0;
}
