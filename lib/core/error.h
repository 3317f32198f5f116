// Errors of the first tier: bad input. Everything a user can get wrong — a missing file,
// a malformed mesh, an unknown scenario key, a value out of range — is reported by throwing one
// cb::InputError, which names the file, the key and what was expected. The CLI catches it, prints
// its message and exits non-zero. Programmer errors are asserts, not InputErrors; a run that fails
// (collision, stuck) ends in its Summary, not in an exception.
#pragma once

#include <stdexcept>
#include <string>

namespace cb {

/// Bad input: the message reads "FILE: KEY: what was expected (got VALUE)". Either part may be empty.
class InputError : public std::runtime_error {
 public:
  InputError(std::string file, std::string key, std::string message)
      : std::runtime_error(Format(file, key, message)),
        file_(std::move(file)),
        key_(std::move(key)),
        message_(std::move(message)) {}

  const std::string& file() const { return file_; }
  const std::string& key() const { return key_; }
  const std::string& message() const { return message_; }

 private:
  static std::string Format(const std::string& file, const std::string& key, const std::string& message) {
    std::string out;
    if (!file.empty()) out += file + ": ";
    if (!key.empty()) out += "key '" + key + "': ";
    return out + message;
  }

  std::string file_, key_, message_;
};

}  // namespace cb
