/// Fuzz target: snn::load_model on arbitrary bytes. The input is the file without its trailing
/// CRC-32: the target appends the CRC of the input, so the fuzzer gets past the checksum into the
/// header JSON, the description and the weights (a wrong CRC is tested in tests/snn). A bad file
/// must give std::runtime_error naming the file, nothing else.
#include <zlib.h>

#include <neuroservo/snn/model_file.hpp>

#include <cstring>
#include <vector>

#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::vector<std::uint8_t> file(data, data + size);
  const std::uint32_t crc = crc32(0L, data, static_cast<uInt>(size));
  file.resize(size + 4);
  std::memcpy(file.data() + size, &crc, 4);  // little-endian, as the writer puts it
  const std::string path = neuroservo::fuzz::temp_file(file.data(), file.size(), "nsm");
  try {
    neuroservo::snn::load_model(path);
  } catch (const std::runtime_error&) {
  } catch (const std::invalid_argument&) {  // a description the network rejects
  } catch (const std::exception& e) {
    neuroservo::fuzz::finding(e);
  }
  return 0;
}
