// User JSON files (CAM.json, SCENE.json, joint maps): one parse with errors a user can act on.
#pragma once

#include <nlohmann/json_fwd.hpp>
#include <string>

namespace nrmf::io {

// The JSON object in `text`; throws nrmf::Error "PATH: not valid JSON (it ends too soon | stops
// at line L, column C | nested too deeply)" or "PATH: expected a JSON object".
nlohmann::json parse_json_object(const std::string& text, const std::string& path);

}  // namespace nrmf::io
