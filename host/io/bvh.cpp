// BVH parsing (line-aware tokens, CRLF/TAB tolerant), evaluation and writing (DESIGN §3).
#include "host/io/bvh.hpp"

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <cmath>
#include <functional>

#include "host/io/text_file.hpp"
#include "kernels/error.hpp"

namespace nrmf::bvh {

using Eigen::Vector3d;

const char* channel_name(Channel c) {
  static const char* n[] = {"Xposition", "Yposition", "Zposition", "Xrotation", "Yrotation", "Zrotation"};
  return n[int(c)];
}

int File::channel_count() const {
  int n = 0;
  for (const auto& j : joints) n += int(j.channels.size());
  return n;
}

std::vector<int> File::first_channel() const {
  std::vector<int> f(joints.size());
  int n = 0;
  for (size_t j = 0; j < joints.size(); ++j) {
    f[j] = n;
    n += int(joints[j].channels.size());
  }
  return f;
}

int File::index_of(const std::string& name) const {
  for (size_t j = 0; j < joints.size(); ++j)
    if (joints[j].name == name) return int(j);
  return -1;
}

namespace {

// A token as it may appear in a one-line error: control and non-ASCII bytes escaped, long ones cut.
std::string printable(const std::string& w) {
  std::string s;
  for (size_t i = 0; i < w.size() && i < 40; ++i) {
    const unsigned char c = static_cast<unsigned char>(w[i]);
    if (c >= 32 && c < 127) {
      s += char(c);
    } else {
      char b[8];
      std::snprintf(b, sizeof b, "\\x%02x", c);
      s += b;
    }
  }
  return w.size() > 40 ? s + "..." : s;
}

// A cursor over the text that knows its line number.
class Lexer {
 public:
  Lexer(const std::string& text, const std::string& source) : s_(text), src_(source) {}

  [[noreturn]] void fail(const std::string& what) const { throw Error(src_ + ":" + std::to_string(line_) + ": " + what); }
  int line() const { return line_; }
  size_t remaining() const { return s_.size() - p_; }

  void skip_space() {
    while (p_ < s_.size()) {
      const char c = s_[p_];
      if (c == '\n') ++line_;
      if (c != ' ' && c != '\t' && c != '\r' && c != '\n') break;
      ++p_;
    }
  }
  bool at_end() {
    skip_space();
    return p_ >= s_.size();
  }
  std::string word() {
    skip_space();
    if (p_ >= s_.size()) fail("unexpected end of file");
    const size_t b = p_;
    while (p_ < s_.size() && !is_space(s_[p_])) ++p_;
    return s_.substr(b, p_ - b);
  }
  void expect(const std::string& w) {
    const std::string got = word();
    if (got != w) fail("expected '" + w + "', found '" + printable(got) + "'");
  }
  // The rest of the current line, trimmed (joint names may contain spaces).
  std::string rest_of_line() {
    while (p_ < s_.size() && (s_[p_] == ' ' || s_[p_] == '\t')) ++p_;
    const size_t b = p_;
    while (p_ < s_.size() && s_[p_] != '\n' && s_[p_] != '\r') ++p_;
    size_t e = p_;
    while (e > b && (s_[e - 1] == ' ' || s_[e - 1] == '\t')) --e;
    return s_.substr(b, e - b);
  }
  double number() {
    const std::string w = word();
    return to_number(w);
  }
  double to_number(const std::string& w) const {
    const char* b = w.data();
    const char* e = w.data() + w.size();
    if (b != e && *b == '+') ++b;
    double v = 0;
    auto r = std::from_chars(b, e, v);
    if (r.ec != std::errc() || r.ptr != e) fail("expected a number, found '" + printable(w) + "'");
    if (!std::isfinite(v)) fail("value '" + w + "' is not finite");
    return v;
  }
  int integer() {
    const std::string w = word();
    int v = 0;
    auto r = std::from_chars(w.data(), w.data() + w.size(), v);
    if (r.ec != std::errc() || r.ptr != w.data() + w.size()) fail("expected an integer, found '" + printable(w) + "'");
    return v;
  }

  // Motion lines: parse exactly `count` numbers that must all be on one line.
  void frame_values(int count, double* out) {
    skip_space();
    if (p_ >= s_.size()) fail("unexpected end of file in MOTION data");
    const int this_line = line_;
    for (int i = 0; i < count; ++i) {
      while (p_ < s_.size() && (s_[p_] == ' ' || s_[p_] == '\t' || s_[p_] == '\r')) ++p_;
      if (p_ >= s_.size() || s_[p_] == '\n') fail("frame has " + std::to_string(i) + " values, expected " + std::to_string(count));
      const char* b = s_.data() + p_;
      const char* e = s_.data() + s_.size();
      if (*b == '+') ++b;
      auto r = std::from_chars(b, e, out[i]);
      if (r.ec != std::errc() || (r.ptr != e && !is_space(*r.ptr))) {
        size_t q = p_;
        while (q < s_.size() && !is_space(s_[q])) ++q;
        fail("expected a number, found '" + printable(s_.substr(p_, q - p_)) + "'");
      }
      if (!std::isfinite(out[i])) fail("value is not finite");
      p_ = size_t(r.ptr - s_.data());
    }
    while (p_ < s_.size() && (s_[p_] == ' ' || s_[p_] == '\t' || s_[p_] == '\r')) ++p_;
    if (p_ < s_.size() && s_[p_] != '\n') fail("frame has more than " + std::to_string(count) + " values");
    (void)this_line;
  }

 private:
  static bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; }
  const std::string& s_;
  const std::string& src_;
  size_t p_ = 0;
  int line_ = 1;
};

bool parse_channel(const std::string& w, Channel& c) {
  static const char* n[] = {"Xposition", "Yposition", "Zposition", "Xrotation", "Yrotation", "Zrotation"};
  for (int i = 0; i < 6; ++i)
    if (w == n[i]) {
      c = Channel(i);
      return true;
    }
  return false;
}

// Bounds that no real skeleton reaches; they keep a hostile file from exhausting the stack or memory.
constexpr int kMaxDepth = 256;
constexpr size_t kMaxJoints = 4096;

void parse_joint(Lexer& lx, File& f, int parent, bool end_site, std::string name, int depth) {
  if (depth > kMaxDepth) lx.fail("hierarchy is deeper than " + std::to_string(kMaxDepth) + " joints");
  if (f.joints.size() >= kMaxJoints) lx.fail("hierarchy has more than " + std::to_string(kMaxJoints) + " joints");
  const int self = int(f.joints.size());
  f.joints.push_back({std::move(name), parent, Vector3d::Zero(), {}, end_site});
  lx.expect("{");
  bool have_offset = false;
  for (;;) {
    const std::string w = lx.word();
    if (w == "}") break;
    if (w == "OFFSET") {
      for (int a = 0; a < 3; ++a) f.joints[self].offset[a] = lx.number();
      have_offset = true;
    } else if (w == "CHANNELS") {
      if (end_site) lx.fail("an End Site has no CHANNELS");
      const int n = lx.integer();
      if (n < 0 || n > 6) lx.fail("CHANNELS count " + std::to_string(n) + " is not in 0..6");
      for (int i = 0; i < n; ++i) {
        const std::string cw = lx.word();
        Channel c;
        if (!parse_channel(cw, c)) lx.fail("unknown channel '" + printable(cw) + "'");
        f.joints[self].channels.push_back(c);
      }
    } else if (w == "JOINT") {
      if (end_site) lx.fail("an End Site has no children");
      std::string child = lx.rest_of_line();
      if (child.empty()) lx.fail("JOINT without a name");
      parse_joint(lx, f, self, false, child, depth + 1);
    } else if (w == "End") {
      lx.expect("Site");
      if (end_site) lx.fail("an End Site has no children");
      parse_joint(lx, f, self, true, f.joints[self].name + "_end", depth + 1);
    } else {
      lx.fail("unexpected '" + printable(w) + "' in joint '" + printable(f.joints[self].name) + "'");
    }
  }
  if (!have_offset) lx.fail("joint '" + f.joints[self].name + "' has no OFFSET");
}

// Twelve significant digits: exact to 1e-9 for unwrapped angles in the thousands of degrees.
std::string fmt(double v) {
  char buf[32];
  if (std::abs(v) < 1e-12) v = 0.0;
  auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, 12);
  return std::string(buf, r.ptr);
}

}  // namespace

File parse(const std::string& text, const std::string& source) {
  Lexer lx(text, source);
  File f;
  lx.expect("HIERARCHY");
  lx.expect("ROOT");
  std::string root = lx.rest_of_line();
  if (root.empty()) lx.fail("ROOT without a name");
  parse_joint(lx, f, -1, false, root, 0);
  const std::string w = lx.word();
  if (w == "ROOT") lx.fail("more than one ROOT is not supported");
  if (w != "MOTION") lx.fail("expected 'MOTION', found '" + printable(w) + "'");
  lx.expect("Frames:");
  f.frames = lx.integer();
  if (f.frames < 0) lx.fail("negative frame count");
  lx.expect("Frame");
  lx.expect("Time:");
  f.frame_time = lx.number();
  if (!(f.frame_time > 0)) lx.fail("Frame Time must be positive");
  // Resampling to 30 fps multiplies the frame count by 30·frame_time; bound it to real capture rates.
  if (f.frame_time < 1e-4 || f.frame_time > 1.0) lx.fail("Frame Time " + fmt(f.frame_time) + " s is outside 0.0001..1 s");
  const int nc = f.channel_count();
  if (nc == 0) lx.fail("the hierarchy has no channels");
  // Every value takes at least two characters (a digit and a separator): refuse a large frame count
  // the file cannot hold before allocating for it (small ones fail below, at the short line).
  if (size_t(f.frames) * size_t(nc) > std::max<size_t>(lx.remaining() / 2 + 1, size_t(1) << 16))
    lx.fail("header announces " + std::to_string(f.frames) + " frames of " + std::to_string(nc) + " values, more than the " +
            std::to_string(lx.remaining()) + " bytes left can hold (truncated?)");
  f.values.resize(size_t(f.frames) * nc);
  for (int t = 0; t < f.frames; ++t) {
    if (lx.at_end()) lx.fail("file ends after " + std::to_string(t) + " of " + std::to_string(f.frames) + " frames (truncated?)");
    lx.frame_values(nc, &f.values[size_t(t) * nc]);
  }
  if (!lx.at_end()) lx.fail("more data than the " + std::to_string(f.frames) + " frames the header announces");
  return f;
}

File read(const std::string& path) { return parse(io::read_file(path), path); }

std::string format(const File& f) {
  // A NaN that reached an output is a bug or a diverged optimisation: say where, write nothing.
  const int nc = f.channel_count();
  for (size_t i = 0; i < f.values.size(); ++i)
    if (!std::isfinite(f.values[i]))
      throw Error("refusing to write an output: BVH frame " + std::to_string(i / size_t(std::max(nc, 1))) + " channel " +
                  std::to_string(i % size_t(std::max(nc, 1))) + " is not finite");
  for (const Joint& j : f.joints)
    if (!j.offset.allFinite()) throw Error("refusing to write an output: joint '" + j.name + "' has a non-finite offset");
  std::string out = "HIERARCHY\n";
  const auto first = f.first_channel();
  // Children in file order; the writer re-nests them depth-first.
  std::vector<std::vector<int>> kids(f.joints.size());
  for (size_t j = 1; j < f.joints.size(); ++j) kids[f.joints[j].parent].push_back(int(j));
  std::vector<int> order;
  std::function<void(int, int)> emit = [&](int j, int depth) {
    const std::string ind(size_t(depth), '\t');
    const Joint& jt = f.joints[j];
    order.push_back(j);
    if (jt.end_site)
      out += ind + "End Site\n";
    else
      out += ind + (jt.parent < 0 ? "ROOT " : "JOINT ") + jt.name + "\n";
    out += ind + "{\n";
    out += ind + "\tOFFSET " + fmt(jt.offset.x()) + " " + fmt(jt.offset.y()) + " " + fmt(jt.offset.z()) + "\n";
    if (!jt.end_site) {
      out += ind + "\tCHANNELS " + std::to_string(jt.channels.size());
      for (Channel c : jt.channels) out += std::string(" ") + channel_name(c);
      out += "\n";
    }
    for (int k : kids[j]) emit(k, depth + 1);
    out += ind + "}\n";
  };
  emit(0, 0);
  out += "MOTION\nFrames: " + std::to_string(f.frames) + "\nFrame Time: " + fmt(f.frame_time) + "\n";
  for (int t = 0; t < f.frames; ++t) {
    bool first_value = true;
    for (int j : order)
      for (size_t c = 0; c < f.joints[j].channels.size(); ++c) {
        if (!first_value) out += ' ';
        first_value = false;
        out += fmt(f.values[size_t(t) * nc + first[j] + c]);
      }
    out += '\n';
  }
  return out;
}

void write(const File& f, const std::string& path) { io::write_file_atomic(path, format(f)); }

void evaluate(const File& f, int frame, Quatd* rotation, Vector3d* translation) {
  const int nc = f.channel_count();
  const double* v = &f.values[size_t(frame) * nc];
  int c = 0;
  for (size_t j = 0; j < f.joints.size(); ++j) {
    const Joint& jt = f.joints[j];
    Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
    Vector3d t = jt.offset;
    for (Channel ch : jt.channels) {
      const double x = v[c++];
      const int k = int(ch);
      if (k < 3)
        t[k] = x;
      else
        R = R * so3::axis_rotation(so3::Axis(k - 3), x * M_PI / 180.0);
    }
    rotation[j] = so3::quat_from_matrix(R);
    translation[j] = t;
  }
}

Skeleton skeleton(const File& f, double scale, bool with_end_sites) {
  Skeleton s;
  std::vector<int> map(f.joints.size(), -1);
  for (size_t j = 0; j < f.joints.size(); ++j) {
    const Joint& jt = f.joints[j];
    if (jt.end_site && !with_end_sites) continue;
    map[j] = s.size();
    s.names.push_back(jt.name);
    s.parents.push_back(jt.parent < 0 ? -1 : map[jt.parent]);
    s.offsets.push_back(jt.offset * scale);
  }
  return s;
}

File from_motion(const Skeleton& skel, double fps, int frames, const Vector3d* root, const Quatd* local) {
  using C = Channel;
  const int J = skel.size();
  File f;
  f.frame_time = 1.0 / fps;
  f.frames = frames;
  const auto kids = skel.children();
  // Depth-first with children in index order, so the file lists joints as a reader expects.
  std::vector<int> file_of(J, -1);
  std::vector<int> skel_of;
  std::function<void(int, int)> add = [&](int j, int parent_file) {
    file_of[j] = int(f.joints.size());
    skel_of.push_back(j);
    // The root's OFFSET stays zero so readers that add and readers that replace agree (DESIGN §3).
    Joint jt{skel.names[j], parent_file, j == 0 ? Vector3d::Zero() : skel.offsets[j], {}, false};
    if (j == 0) jt.channels = {C::Xposition, C::Yposition, C::Zposition};
    jt.channels.insert(jt.channels.end(), {C::Zrotation, C::Yrotation, C::Xrotation});
    f.joints.push_back(jt);
    const int self = file_of[j];
    for (int k : kids[j]) add(k, self);
    if (kids[j].empty()) {
      f.joints.push_back({skel.names[j] + "_end", self, Vector3d::Zero(), {}, true});
      skel_of.push_back(-1);
    }
  };
  add(0, -1);
  const int nc = f.channel_count();
  f.values.assign(size_t(frames) * nc, 0.0);
  so3::EulerOrder zyx;
  so3::EulerOrder::parse("ZYX", zyx);
  std::vector<Vector3d> prev(J, Vector3d::Zero());
  for (int t = 0; t < frames; ++t) {
    double* v = &f.values[size_t(t) * nc];
    int c = 0;
    for (int fj : skel_of) {
      if (fj < 0) continue;
      if (fj == 0)
        for (int a = 0; a < 3; ++a) v[c++] = root[t][a] + skel.offsets[0][a];
      Vector3d e = so3::euler_from_matrix(zyx, so3::matrix_from_quat(local[size_t(t) * J + fj])) * (180.0 / M_PI);
      // Keep each channel on the branch nearest the previous frame so curves stay continuous.
      if (t > 0)
        for (int a = 0; a < 3; ++a) e[a] += 360.0 * std::round((prev[fj][a] - e[a]) / 360.0);
      prev[fj] = e;
      for (int a = 0; a < 3; ++a) v[c++] = e[a];
    }
  }
  return f;
}

}  // namespace nrmf::bvh
