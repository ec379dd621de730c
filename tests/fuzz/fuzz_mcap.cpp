/// Fuzz target: the MCAP reader (common/mcap) on arbitrary bytes: open (summary or scan), then
/// every message. A bad file must give mcap::FormatError (or std::runtime_error), nothing else.
/// CRCs of 0 mean "not computed" in MCAP, so the fuzzer reaches past them.
#include <neuroservo/mcap/reader.hpp>

#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = neuroservo::fuzz::temp_file(data, size, "mcap");
  try {
    neuroservo::mcap::Reader reader(path);
    unsigned sum = 0;  // touches every byte handed out, so ASan sees a view past its buffer
    reader.read([&](const neuroservo::mcap::Channel&, const neuroservo::mcap::MessageView& m) {
      for (std::size_t i = 0; i < m.size; ++i) sum += static_cast<unsigned>(m.data[i]);
    });
    if (sum == 0xdeadbeef) std::fprintf(stderr, " ");  // keeps the loop
  } catch (const std::runtime_error&) {  // FormatError is one
  } catch (const std::exception& e) {
    neuroservo::fuzz::finding(e);
  }
  return 0;
}
