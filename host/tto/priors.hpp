// Which priors a task uses (DESIGN §4 `--priors`): a set of the registry's names (prior.hpp).
// Every ablation row of the experiments is one of these, and so is the CLI's switch.
#pragma once

#include <string>
#include <string_view>

namespace nrmf::tto {

class Priors {
 public:
  Priors();  // every prior of the registry
  static Priors none();
  // Throws nrmf::Error on a name the registry does not know (a typo must not read as "off").
  bool has(std::string_view name) const;
  Priors with(std::string_view name) const;
  Priors without(std::string_view name) const;
  bool operator==(const Priors&) const = default;
  // The names in the registry's order, comma-separated, or "none".
  std::string to_string() const;

 private:
  explicit Priors(unsigned bits) : bits_(bits) {}
  unsigned bits_;
};

// A comma list of the registry's names (any order, no repeats), or none; throws nrmf::Error
// naming the item it does not know.
Priors parse_priors(const std::string& list);
// The `--priors` help: every name with what its switch turns on.
std::string priors_help();

}  // namespace nrmf::tto
