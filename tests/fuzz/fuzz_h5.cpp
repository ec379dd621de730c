/// Fuzz target: dataset loading (tools/neuroservo/h5_read.hpp, what `train` and `eval control`
/// read) on an arbitrary file: every attribute and dataset those sub-commands read, by their
/// names. A bad file must give std::runtime_error naming the file, nothing else (an H5::Exception
/// is not a std::exception: it would end the CLI with "terminate called").
#include "fuzz_support.hpp"
#include "h5_read.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = neuroservo::fuzz::temp_file(data, size, "h5");
  try {
    neuroservo::cli::h5::In f(path);
    for (const char* a : {"module", "generator"}) {
      try {
        f.attr_string(a);
      } catch (const std::runtime_error&) {
      }
    }
    for (const char* a : {"seed", "s_T_um"}) {
      try {
        f.attr_double(a);
      } catch (const std::runtime_error&) {
      }
    }
    for (const char* d : {"s", "s_prev", "inside_prev", "tau_tilde", "episode", "history", "next"}) {
      try {
        f.read(d, d[0] == 's' || d[0] == 't' ? 3 : 0);
      } catch (const std::runtime_error&) {
      }
    }
  } catch (const std::runtime_error&) {
  } catch (const std::exception& e) {
    neuroservo::fuzz::finding(e);
  } catch (...) {
    std::fprintf(stderr, "fuzz finding: a non-std exception (H5::Exception?) escaped\n");
    std::abort();
  }
  return 0;
}
