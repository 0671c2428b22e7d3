// Parsing user JSON files with one-line errors (json_text.hpp).
#include "host/io/json_text.hpp"

#include <algorithm>
#include <nlohmann/json.hpp>

#include "kernels/error.hpp"

namespace nrmf::io {

nlohmann::json parse_json_object(const std::string& text, const std::string& path) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    // The parser's own text ("[json.exception.parse_error.101] ... last read: ...") means nothing
    // to a user; where it stopped does.
    const size_t at = std::min(text.size(), e.byte > 0 ? e.byte - 1 : 0);
    const size_t line = 1 + size_t(std::count(text.begin(), text.begin() + long(at), '\n'));
    const size_t nl = text.rfind('\n', at == 0 ? 0 : at - 1);
    const size_t column = at - (nl == std::string::npos || at == 0 ? 0 : nl + 1) + 1;
    throw Error(path + ": not valid JSON (" +
                (at >= text.size() ? std::string("it ends too soon")
                                   : "stops at line " + std::to_string(line) + ", column " + std::to_string(column)) +
                ")");
  } catch (const nlohmann::json::exception&) {
    throw Error(path + ": not valid JSON (nested too deeply)");
  }
  if (!j.is_object()) throw Error(path + ": expected a JSON object");
  return j;
}

}  // namespace nrmf::io
