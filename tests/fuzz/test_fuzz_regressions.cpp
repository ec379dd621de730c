/// Regression tests of the fuzzers' findings (tests/README.md "Fuzzing"): each feeds the input
/// that failed a fuzz target (kept in tests/fuzz/regressions and in the target's corpus) through
/// the normal API and asserts the clear error.
#include <gtest/gtest.h>

#include <neuroservo/io/config.hpp>
#include <neuroservo/mcap/reader.hpp>
#include <neuroservo/msgs/msgs.hpp>
#include <neuroservo/snn/model_file.hpp>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "distance_input.hpp"
#include "launcher.hpp"

namespace {
std::string regression(const std::string& name) {
  return std::string(NEUROSERVO_SOURCE_DIR) + "/tests/fuzz/regressions/" + name;
}
std::string temp_yaml(const std::string& name, const std::string& text) {
  const auto p = std::filesystem::temp_directory_path() /
                 ("fuzz_regression_" + std::to_string(::getpid()) + "_" + name + ".yaml");
  std::ofstream(p) << text;
  return p.string();
}
template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const neuroservo::io::ConfigError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

// fuzz_mcap: magic, then a Header record declaring 0x1b0000008000 bytes in a 27-byte file. Open
// noted the cut Header but left the scan's end at 0, so read() wrapped `end - offset` and asked
// for a buffer of the declared length (allocation-size-too-big under ASan, bad_alloc without).
TEST(FuzzRegressions, McapFileEndingInsideItsHeaderReadsAsEmpty) {
  neuroservo::mcap::Reader r(regression("mcap_header_cut_huge_len"));
  EXPECT_FALSE(r.closed());
  EXPECT_NE(r.end_note().find("inside its Header record"), std::string::npos) << r.end_note();
  int messages = 0;
  r.read([&](const auto&, const auto&) { ++messages; });
  EXPECT_EQ(messages, 0);
}

// fuzz_launch: a services entry holding a YAML complex key ("? - name: ..."). finish() read every
// key as a string, so yaml-cpp's "bad conversion" (no file, no key) escaped instead of the
// ConfigError every config reader gives; the key is now named as unknown.
TEST(FuzzRegressions, ConfigKeyThatIsAListIsAnUnknownKey) {
  const std::string e =
      error_of([] { neuroservo::launch::load_launch_file(regression("launch_complex_key")); });
  EXPECT_NE(e.find("unknown key(s) "), std::string::npos) << e;
  EXPECT_NE(e.find("[{name: \"pfc_predictstep k, so the\"}]"), std::string::npos) << e;
  auto cfg = neuroservo::io::ConfigReader::from_string("a: 1\n? [x, y]\n: 2\n", "k.yaml");
  cfg.get<int>("a", 0);
  const std::string e2 = error_of([&] { cfg.finish(); });
  EXPECT_NE(e2.find("k.yaml: unknown key(s) '[x, y]'"), std::string::npos) << e2;
}

// Found beside it by reading the launch reader: an env entry whose name or value is a list or a
// map threw the same bare "bad conversion".
TEST(FuzzRegressions, LaunchEnvValueThatIsAListIsAConfigError) {
  const auto p = temp_yaml("env", "env: {A: [1, 2]}\nservices:\n  - {name: s, exec: true}\n");
  const std::string e = error_of([&] { neuroservo::launch::load_launch_file(p); });
  std::filesystem::remove(p);
  EXPECT_NE(e.find("key 'env' must be a map of NAME: value"), std::string::npos) << e;
}

// fuzz_model: a header length of 2^64 - 1. "20 + hlen + 4 > size" wrapped around and passed, the
// header parsed as the JSON number 6, and nlohmann's type_error ("cannot use value() with
// number") escaped instead of the loader's "model file '...': ..." error.
TEST(FuzzRegressions, ModelHeaderLengthThatWrapsIsTruncated) {
  const std::string path = regression("model_header_length_wraps.nsm");
  try {
    neuroservo::snn::load_model(path);
    FAIL() << "loaded";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "model file '" + path + "': truncated header");
  }
}

// fuzz_cdr: a Torque payload whose encapsulation id is 0x0101 (neither CDR_BE nor CDR_LE).
// fastddsgen's deserialize catches only NotEnoughMemoryException, so Fast CDR's
// BadParamException escaped into Fast DDS's receive path; the type support every Reader<T>
// registers (dds::CheckedType) now reports the sample as not valid, and Fast DDS drops it.
TEST(FuzzRegressions, CdrPayloadWithUnknownEncapsulationIsNotASample) {
  std::ifstream f(regression("cdr_torque_bad_encapsulation"), std::ios::binary);
  const std::string bytes{std::istreambuf_iterator<char>(f), {}};
  ASSERT_EQ(bytes[0], 7);  // fuzz_cdr's type index of Torque
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(bytes.size()));
  std::memcpy(payload.data, bytes.data() + 1, bytes.size() - 1);
  payload.length = static_cast<std::uint32_t>(bytes.size() - 1);
  neuroservo::dds::TypeSupport<neuroservo::msg::Torque>::type type;
  neuroservo::msg::Torque sample;
  EXPECT_FALSE(type.deserialize(&payload, &sample));
}

// fuzz_distance: a number beyond a double (444444444444444444e4444444444). nlohmann reports it as
// out_of_range, not parse_error, so it escaped the "not valid JSON" wrapper (the CLI printed
// nlohmann's bare message).
TEST(FuzzRegressions, DistanceLineWithANumberBeyondDoubleIsNotValidJson) {
  std::ifstream f(regression("distance_number_overflow"), std::ios::binary);
  const std::string line{std::istreambuf_iterator<char>(f), {}};
  std::optional<nlohmann::json> id;
  try {
    neuroservo::cli::distance::parse_line(line, id);
    FAIL() << "parsed";
  } catch (const neuroservo::cli::distance::BadInput& e) {
    EXPECT_EQ(std::string(e.what()).rfind("not valid JSON (", 0), 0u) << e.what();
  }
}

// fuzz_model, the same finding's second half: a header that is JSON but not an object (here
// [1], tests/fuzz/corpus/model/header_not_object with its CRC) threw nlohmann's type_error.
TEST(FuzzRegressions, ModelHeaderThatIsNotAnObjectIsABadHeader) {
  const std::string path = regression("model_header_not_object.nsm");
  try {
    neuroservo::snn::load_model(path);
    FAIL() << "loaded";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "model file '" + path + "': bad header: not a JSON object");
  }
}

// fuzz_model: the tiny seed itself, a network without fixed weights. load_model memcpy'd into
// the empty vector's null data pointer (undefined behaviour, UBSan); it loads now.
TEST(FuzzRegressions, ModelWithoutFixedWeightsLoads) {
  const auto m = neuroservo::snn::load_model(regression("model_no_fixed_weights.nsm"));
  EXPECT_EQ(m.network.fixed_weights().size(), 0);
  EXPECT_GT(m.network.parameters().size(), 0);
}

// fuzz_mcap: a 435-byte file whose compressed chunk declares more uncompressed bytes than
// vector::max_size(); resize() threw std::length_error (not a FormatError) before decompressing.
TEST(FuzzRegressions, McapChunkDeclaringMoreThanItsDataCanHoldIsAFormatError) {
  std::string error;
  try {
    neuroservo::mcap::Reader r(regression("mcap_chunk_declares_huge_size"));
    r.read([](const auto&, const auto&) {});
  } catch (const neuroservo::mcap::FormatError& e) {
    error = e.what();
  }
  EXPECT_NE(error.find("uncompressed bytes, more than"), std::string::npos) << error;
}
