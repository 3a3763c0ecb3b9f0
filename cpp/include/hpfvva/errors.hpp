// Errors that name the setting they concern, so that a front end can name the input that set it (a scenario
// file's table and key) without reading the message text.
#pragma once
#include <stdexcept>
#include <string>
#include <utility>

namespace hpfvva {

// Bad input: `setting` is the settings-struct member at fault (e.g. "goal", "sigma_backward", "u_min").
class SettingError : public std::invalid_argument {
 public:
  SettingError(std::string setting, const std::string& message)
      : std::invalid_argument(message), setting_(std::move(setting)) {}
  const std::string& setting() const { return setting_; }

 private:
  std::string setting_;
};

}  // namespace hpfvva
