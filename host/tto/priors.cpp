// The `--priors` sets of priors.hpp over the registry's names.
#include "host/tto/priors.hpp"

#include <sstream>

#include "host/tto/prior.hpp"
#include "kernels/error.hpp"

namespace nrmf::tto {

namespace {

int index_of(std::string_view name) {
  const std::vector<PriorEntry>& r = prior_registry();
  for (size_t i = 0; i < r.size(); ++i)
    if (name == r[i].name) return int(i);
  return -1;
}

int checked_index(std::string_view name) {
  const int i = index_of(name);
  if (i < 0) throw Error("no prior is named '" + std::string(name) + "'");
  return i;
}

std::string known_names() {
  std::string s;
  for (const PriorEntry& e : prior_registry()) s += std::string(e.name) + ", ";
  return s + "or none";
}

}  // namespace

Priors::Priors() : bits_((1u << prior_registry().size()) - 1) {}
Priors Priors::none() { return Priors(0u); }
bool Priors::has(std::string_view name) const { return (bits_ >> checked_index(name)) & 1u; }
Priors Priors::with(std::string_view name) const { return Priors(bits_ | (1u << checked_index(name))); }
Priors Priors::without(std::string_view name) const { return Priors(bits_ & ~(1u << checked_index(name))); }

std::string Priors::to_string() const {
  std::string s;
  for (const PriorEntry& e : prior_registry())
    if (has(e.name)) {
      if (!s.empty()) s += ',';
      s += e.name;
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
    if (index_of(item) < 0) throw Error("--priors: unknown prior '" + item + "' in '" + list + "' (use " + known_names() + ")");
    if (p.has(item)) throw Error("--priors: '" + item + "' is listed twice in '" + list + "'");
    p = p.with(item);
    ++count;
  }
  if (count == 0) throw Error("--priors: the list is empty (use " + known_names() + ")");
  return p;
}

}  // namespace nrmf::tto
