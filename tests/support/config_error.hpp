#pragma once
/// @file config_error.hpp
/// What the tests of the config readers share: a file read from a string, as a service reads its
/// own, and the message of the io::ConfigError a reader throws (the file, the key, the range).
#include <functional>
#include <string>

#include <neuroservo/io/config.hpp>

namespace neuroservo::test {

/// `loader(reader)` on `yaml`, named `file` in messages.
template <class F>
auto load(F loader, const std::string& yaml, const std::string& file) {
  auto cfg = io::ConfigReader::from_string(yaml, file);
  return loader(cfg);
}

/// The message of the exception of type E `f` throws; "" when it throws none.
template <class E>
std::string error_message(const std::function<void()>& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  }
  return "";
}

/// The message of the io::ConfigError `f` throws; "" when it throws none.
inline std::string config_error(const std::function<void()>& f) {
  return error_message<io::ConfigError>(f);
}

}  // namespace neuroservo::test
