// The length unit and up axis of a user's input (--units, --up; DESIGN §4), and the check that
// refuses joints or motion that are not a human body in metres with Y up, naming the likely cause.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace nrmf {

struct InputFrame {
  double metres_per_unit = 1.0;
  bool units_given = false;                               // --units: the height is still checked
  Eigen::Matrix3d to_y_up = Eigen::Matrix3d::Identity();  // the input's axes to nrmf's (a rotation)
  bool up_given = false;                                  // --up: the up check is the user's word
};

// units: "" (metres), "m", "cm", "mm", "in", "ft"; up: "" (+Y), "y", "z", "x", "-y", "-z", "-x"
// (where the body's head points). Throws on other names.
InputFrame parse_input_frame(const std::string& units, const std::string& up);

// Scales to metres and turns to Y up, in place (non-finite entries, hidden joints, stay).
void apply_input_frame(const InputFrame& frame, std::vector<Eigen::Vector3d>& joints);

// Height of the body (head to ankle along the spine and legs, each bone its median length over
// the frames), metres if the joints are; NaN when no frame shows the bones.
double body_height(const std::vector<Eigen::Vector3d>& joints, int frames);

// Throws a one-line error naming `source`, the measurement and the cure when the body is outside
// 0.5-2.5 m (millimetres, centimetres or inches read as metres: `units_cure` says what to change,
// "--units" for joints) or its feet-to-head direction points along another axis than +Y in most
// frames (unless the up axis was given).
void check_human_body(const std::vector<Eigen::Vector3d>& joints, int frames, const std::string& source, const InputFrame& frame,
                      const std::string& units_cure = "");

// What a joints input goes through (--units, --up): parsed, applied, then checked, in place.
void to_metres_y_up(std::vector<Eigen::Vector3d>& joints, int frames, const std::string& source, const std::string& units,
                    const std::string& up);

}  // namespace nrmf
