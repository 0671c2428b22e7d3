// Which of the learned priors a task uses (issue 14 item 7; DESIGN §4 `--priors`): every
// ablation row of the experiments is one of these, and so is the CLI's switch.
#pragma once

#include <string>

namespace nrmf::tto {

struct Priors {
  // window: the Gaussian over 21-frame windows of joint positions (window_prior.hpp), where a task
  // uses it (denoise, fit2d; in-betweening only with InbetweenOptions::w_window set). library:
  // motion matching on the model's motion library (host/fields/motion_library), in-betweening only.
  bool pose = true, velocity = true, acceleration = true, window = true, library = true;

  static Priors none() { return {false, false, false, false, false}; }
  bool motion() const { return velocity || acceleration; }  // Stage II has something to add
  bool operator==(const Priors&) const = default;
  // "pose,velocity,acceleration,window,library", a subset in that order, or "none".
  std::string to_string() const;
};

// A comma list of pose, velocity, acceleration, window, library (any order, no repeats), or none; throws
// nrmf::Error naming the item it does not know.
Priors parse_priors(const std::string& list);

}  // namespace nrmf::tto
