// Parsing and naming the `--priors` lists of priors.hpp.
#include "host/tto/priors.hpp"

#include <sstream>

#include "kernels/error.hpp"

namespace nrmf::tto {

std::string Priors::to_string() const {
  std::string s;
  for (const auto& [on, name] :
       {std::pair{pose, "pose"}, {velocity, "velocity"}, {acceleration, "acceleration"}, {window, "window"}, {library, "library"}})
    if (on) {
      if (!s.empty()) s += ',';
      s += name;
    }
  return s.empty() ? "none" : s;
}

Priors parse_priors(const std::string& list) {
  if (list == "none") return Priors::none();
  if (!list.empty() && (list.front() == ',' || list.back() == ',')) throw Error("--priors: an empty item in '" + list + "'");
  Priors p = Priors::none();
  std::stringstream in(list);
  std::string item;
  int count = 0;
  while (std::getline(in, item, ',')) {
    bool* slot = item == "pose"           ? &p.pose
                 : item == "velocity"     ? &p.velocity
                 : item == "acceleration" ? &p.acceleration
                 : item == "window"       ? &p.window
                 : item == "library"      ? &p.library
                                          : nullptr;
    if (!slot)
      throw Error("--priors: unknown prior '" + item + "' in '" + list + "' (use pose, velocity, acceleration, window, library or none)");
    if (*slot) throw Error("--priors: '" + item + "' is listed twice in '" + list + "'");
    *slot = true;
    ++count;
  }
  if (count == 0) throw Error("--priors: the list is empty (use pose, velocity, acceleration, window, library or none)");
  return p;
}

}  // namespace nrmf::tto
