// The one error type for bad hierarchies and bad files; the bindings map it to
// amrstitch.HierarchyError.
#pragma once

#include <stdexcept>
#include <string>

namespace amrstitch {

class HierarchyError : public std::runtime_error {
  public:
    explicit HierarchyError(const std::string& what) : std::runtime_error(what) {}
};

}  // namespace amrstitch
