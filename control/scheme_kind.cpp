#include <iterator>

#include "control/controller_scheme.hpp"

namespace antisway::control {

std::string_view to_string(SchemeKind kind) { return kSchemeNames[static_cast<int>(kind)]; }

bool scheme_from_string(std::string_view name, SchemeKind& kind) {
  for (int i = 0; i < static_cast<int>(std::size(kSchemeNames)); ++i) {
    if (kSchemeNames[i] == name) {
      kind = static_cast<SchemeKind>(i);
      return true;
    }
  }
  return false;
}

}  // namespace antisway::control
