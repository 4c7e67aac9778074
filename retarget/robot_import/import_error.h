// The one error of kinema_robot import: bad input (a missing folder, XML that does not parse, a
// mesh or licence that cannot be found, an output folder that exists) or a model MuJoCo 2.2.2
// still rejects after conversion. The message names the file, the line where there is one, and
// the option that fixes it where there is one; it never starts with the program's name.
#pragma once

#include <stdexcept>
#include <string>

namespace kinema::robot_import {

class ImportError : public std::runtime_error {
 public:
  explicit ImportError(const std::string& what) : std::runtime_error(what) {}
};

}  // namespace kinema::robot_import
