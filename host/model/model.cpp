// Model file I/O over HDF5 (layout in docs/model-format.md).
#include "host/model/model.hpp"

#include <cmath>

#include "host/priors/rotation_prior.hpp"
#include "host/priors/window_prior.hpp"
#include "host/io/checksum.hpp"
#include "host/io/hdf5_file.hpp"
#include "host/io/text_file.hpp"
#include "kernels/error.hpp"

namespace nrmf {

namespace {

std::string layer_name(const std::string& g, const char* part, int i) {
  char b[64];
  std::snprintf(b, sizeof b, "/%s_%02d", part, i);
  return g + b;
}

std::string join(const std::vector<int>& v) {
  std::string s;
  for (size_t i = 0; i < v.size(); ++i) {
    if (i) s += ',';
    s += std::to_string(v[i]);
  }
  return s;
}

std::vector<int> split_ints(const std::string& s, const std::string& what) {
  std::vector<int> out;
  size_t p = 0;
  while (p < s.size()) {
    const size_t q = s.find(',', p);
    try {
      out.push_back(std::stoi(s.substr(p, q == std::string::npos ? std::string::npos : q - p)));
    } catch (const std::exception&) {
      throw Error(what + ": cannot read layer widths '" + s + "'");
    }
    if (q == std::string::npos) break;
    p = q + 1;
  }
  return out;
}

void write_layer(h5::File& h, const std::string& name, const mlp::FieldNet& n, const mlp::LayerView& v) {
  h.create_group(name);
  h.write(name + "/W", std::vector<float>(n.params.begin() + long(v.w), n.params.begin() + long(v.w + size_t(v.in) * v.out)),
          {v.out, v.in});
  h.write(name + "/b", std::vector<float>(n.params.begin() + long(v.b), n.params.begin() + long(v.b + v.out)), {v.out});
}

void read_layer(const h5::File& h, const std::string& name, mlp::FieldNet& n, const mlp::LayerView& v, const std::string& what) {
  std::vector<long> shape;
  const auto W = h.read_floats(name + "/W", &shape);
  if (shape != std::vector<long>{v.out, v.in})
    throw Error(what + ": " + name + "/W has shape " + std::to_string(shape.size() == 2 ? shape[0] : -1) + "x" +
                std::to_string(shape.size() == 2 ? shape[1] : -1) + ", expected " + std::to_string(v.out) + "x" + std::to_string(v.in));
  const auto b = h.read_floats(name + "/b", &shape);
  if (shape != std::vector<long>{v.out}) throw Error(what + ": " + name + "/b has the wrong shape");
  std::copy(W.begin(), W.end(), n.params.begin() + long(v.w));
  std::copy(b.begin(), b.end(), n.params.begin() + long(v.b));
}

}  // namespace

uint32_t NetIo::checksum(const mlp::FieldNet& n) {
  uint32_t crc = io::crc32_update(0, n.params.data(), n.params.size() * sizeof(float));
  crc = io::crc32_update(crc, n.input_mean.data(), n.input_mean.size() * sizeof(float));
  return io::crc32_update(crc, n.input_scale.data(), n.input_scale.size() * sizeof(float));
}

void NetIo::write(h5::File& h, const std::string& g, const mlp::FieldNet& n) {
  h.create_group(g);
  const auto& s = n.spec;
  h.set_attr(g, "in_dim", double(s.in_dim));
  h.set_attr(g, "joints", double(s.joints));
  h.set_attr(g, "enc_hidden", double(s.enc_hidden));
  h.set_attr(g, "enc_out", double(s.enc_out));
  h.set_attr(g, "dec_hidden", join(s.dec_hidden));
  h.set_attr(g, "softplus_beta", double(s.beta));
  h.write(g + "/parents", std::vector<int64_t>(s.parents.begin(), s.parents.end()), {s.joints});
  h.write(g + "/input_mean", n.input_mean, {s.joints, s.in_dim});
  h.write(g + "/input_scale", n.input_scale, {s.joints, s.in_dim});
  for (int j = 0; j < s.joints; ++j) {
    write_layer(h, layer_name(g, "enc1", j), n, n.enc1[j]);
    write_layer(h, layer_name(g, "enc2", j), n, n.enc2[j]);
  }
  for (size_t l = 0; l < n.dec.size(); ++l) write_layer(h, layer_name(g, "dec", int(l)), n, n.dec[l]);
  h.set_attr(g, "weights_crc32", double(checksum(n)));
}

mlp::FieldNet NetIo::read(const h5::File& h, const std::string& g, const std::string& what) {
  if (!h.exists(g)) throw Error(what + ": missing group " + g);
  mlp::FieldNetSpec s;
  auto count = [&](const char* key, int lo, int hi) {
    const double v = h.attr_double(g, key);
    if (!(v >= lo && v <= hi) || v != std::floor(v)) throw Error(what + ": " + g + " attribute " + key + " is out of range");
    return int(v);
  };
  s.in_dim = count("in_dim", 1, 1024);
  s.joints = count("joints", 1, 256);
  s.enc_hidden = count("enc_hidden", 1, 4096);
  s.enc_out = count("enc_out", 1, 4096);
  s.dec_hidden = split_ints(h.attr_string(g, "dec_hidden"), what);
  if (s.dec_hidden.size() > 64) throw Error(what + ": " + g + " has more than 64 decoder layers");
  for (int w : s.dec_hidden)
    if (w < 1 || w > 65536) throw Error(what + ": " + g + " decoder width out of range");
  // Refuse an architecture whose weights the file cannot hold before allocating them.
  if (s.parameter_count() > h.size_bytes() / sizeof(float))
    throw Error(what + ": " + g + " declares " + std::to_string(s.parameter_count()) + " parameters, more than the file holds");
  s.beta = float(h.attr_double(g, "softplus_beta"));
  if (!(s.beta > 0) || !std::isfinite(s.beta)) throw Error(what + ": " + g + " softplus_beta must be positive");
  std::vector<long> shape;
  const auto parents = h.read_ints(g + "/parents", &shape);
  if (shape != std::vector<long>{s.joints}) throw Error(what + ": " + g + "/parents has the wrong shape");
  for (size_t j = 0; j < parents.size(); ++j)
    if (parents[j] < -1 || parents[j] >= int64_t(j)) throw Error(what + ": " + g + "/parents must precede their children");
  s.parents.assign(parents.begin(), parents.end());
  mlp::FieldNet n = mlp::FieldNet::create(s, 0);
  n.input_mean = h.read_floats(g + "/input_mean", &shape);
  if (shape != std::vector<long>{s.joints, s.in_dim}) throw Error(what + ": " + g + "/input_mean has the wrong shape");
  n.input_scale = h.read_floats(g + "/input_scale", &shape);
  if (shape != std::vector<long>{s.joints, s.in_dim}) throw Error(what + ": " + g + "/input_scale has the wrong shape");
  for (int j = 0; j < s.joints; ++j) {
    read_layer(h, layer_name(g, "enc1", j), n, n.enc1[j], what);
    read_layer(h, layer_name(g, "enc2", j), n, n.enc2[j], what);
  }
  for (size_t l = 0; l < n.dec.size(); ++l) read_layer(h, layer_name(g, "dec", int(l)), n, n.dec[l], what);
  n.validate(what + " " + g);
  if (double(checksum(n)) != h.attr_double(g, "weights_crc32"))
    throw Error(what + ": " + g + " weights do not match their checksum (the file is corrupted)");
  return n;
}

void save_model(const Model& m, const std::string& path) {
  io::AtomicOutput out(path);
  {
    h5::File h = h5::File::create(out.temp_path());
    h.set_attr("/", "format", "nrmf-model");
    h.set_attr("/", "format_version", double(kModelFormatVersion));
    h.set_attr("/", "fps", m.fps);
    h.set_attr("/", "conventions", kConventions);
    h.set_attr("/", "distances", kDistances);
    h.set_attr("/", "provenance", m.provenance.dump());
    h.create_group("/skeleton");
    std::string names;
    for (size_t j = 0; j < m.skeleton.names.size(); ++j) {
      if (j) names += ',';
      names += m.skeleton.names[j];
    }
    h.set_attr("/skeleton", "names", names);
    h.write("/skeleton/parents", std::vector<int64_t>(m.skeleton.parents.begin(), m.skeleton.parents.end()), {m.skeleton.size()});
    std::vector<double> off;
    for (const auto& o : m.skeleton.offsets) off.insert(off.end(), {o.x(), o.y(), o.z()});
    h.write("/skeleton/offsets", off, {m.skeleton.size(), 3});
    h.create_group("/fields");
    for (int k = 0; k < 3; ++k) NetIo::write(h, std::string("/fields/") + field_name(FieldKind(k)), m.fields[k]);
    if (!m.rotation_prior.empty()) write_rotation_prior(h, m.rotation_prior);
    if (!m.window_prior.empty()) write_window_prior(h, m.window_prior);
    if (!m.trajectory.empty()) {
      NetIo::write(h, "/trajectory_field", m.trajectory.net);
      h.set_attr("/trajectory_field", "length", double(m.trajectory.length));
    }
    if (!m.window_denoiser.empty()) {
      const WindowDenoiser& d = m.window_denoiser;
      h.create_group("/window_denoiser");
      for (const auto& [key, value] :
           {std::pair<const char*, int>{"length", d.length}, {"joints", d.joints}, {"hidden", d.hidden}, {"layers", d.layers}})
        h.set_attr("/window_denoiser", key, double(value));
      h.write("/window_denoiser/params", d.params, {long(d.params.size())});
      h.write("/window_denoiser/scale", std::vector<float>(d.scale.data(), d.scale.data() + d.scale.size()), {long(d.scale.size())});
    }
    if (m.motion_library && !m.motion_library->empty()) m.motion_library->write(h);
  }
  out.commit();
}

Model load_model(const std::string& path) {
  const h5::File h = h5::File::open(path);
  std::string format;
  try {
    format = h.attr_string("/", "format");
  } catch (const Error&) {
  }
  if (format != "nrmf-model") throw Error(path + ": not an nrmf model file");
  const double version = h.attr_double("/", "format_version");
  if (version == 1.0) throw Error(path + ": model format version 1 carries no weights checksum; retrain it with this nrmf");
  if (version != double(kModelFormatVersion)) throw Error(path + ": unsupported model format version");
  Model m;
  m.fps = h.attr_double("/", "fps");
  if (m.fps != kInternalFps) throw Error(path + ": model frame rate must be 30 fps");
  try {
    m.provenance = nlohmann::json::parse(h.attr_string("/", "provenance"));
  } catch (const nlohmann::json::exception&) {
    throw Error(path + ": provenance is not valid JSON");
  }
  std::vector<long> shape;
  const auto parents = h.read_ints("/skeleton/parents", &shape);
  const auto offsets = h.read_doubles("/skeleton/offsets", &shape);
  const std::string names = h.attr_string("/skeleton", "names");
  Skeleton s;
  size_t p = 0;
  while (true) {
    const size_t q = names.find(',', p);
    s.names.push_back(names.substr(p, q == std::string::npos ? std::string::npos : q - p));
    if (q == std::string::npos) break;
    p = q + 1;
  }
  if (parents.size() != s.names.size() || offsets.size() != 3 * s.names.size()) throw Error(path + ": skeleton arrays disagree");
  s.parents.assign(parents.begin(), parents.end());
  for (size_t j = 0; j < s.names.size(); ++j) s.offsets.emplace_back(offsets[3 * j], offsets[3 * j + 1], offsets[3 * j + 2]);
  s.validate();
  if (!s.same_topology(canonical_body())) throw Error(path + ": skeleton is not the canonical SMPL-22 body");
  m.skeleton = s;
  for (int k = 0; k < 3; ++k) {
    m.fields[k] = NetIo::read(h, std::string("/fields/") + field_name(FieldKind(k)), path);
    if (m.fields[k].spec.in_dim != field_in_dim(FieldKind(k)) || m.fields[k].spec.joints != kModelledJoints)
      throw Error(path + ": field '" + field_name(FieldKind(k)) + "' has the wrong input size");
  }
  if (h.exists("/rotation_prior")) m.rotation_prior = read_rotation_prior(h, path);
  if (h.exists("/window_prior")) m.window_prior = read_window_prior(h, path);
  if (h.exists("/trajectory_field")) {
    m.trajectory.net = NetIo::read(h, "/trajectory_field", path);
    const double length = h.attr_double("/trajectory_field", "length");
    const mlp::FieldNetSpec& s = m.trajectory.net.spec;
    if (s.joints != m.skeleton.size() || !(length >= 2 && length <= 200) || s.in_dim != 3 * int(length))
      throw Error(path + ": /trajectory_field does not take windows of the skeleton's joints");
    m.trajectory.length = int(length);
  }
  if (h.exists("/window_denoiser")) {
    auto count = [&](const char* key, int lo, int hi) {
      const double v = h.attr_double("/window_denoiser", key);
      if (!(v >= lo && v <= hi) || v != std::floor(v)) throw Error(path + ": /window_denoiser has a bad " + key);
      return int(v);
    };
    WindowDenoiser d;
    d.length = count("length", 2, 200), d.joints = count("joints", 1, 200), d.hidden = count("hidden", 1, 8192),
    d.layers = count("layers", 1, 16);
    const auto shape = d.shape();
    std::vector<long> dims;
    d.params = h.read_floats("/window_denoiser/params", &dims);
    const std::vector<float> scale = h.read_floats("/window_denoiser/scale", &dims);
    if (d.params.size() != shape.back().b + size_t(shape.back().out) || scale.size() != size_t(d.dimension()))
      throw Error(path + ": /window_denoiser's arrays do not fit its shape");
    for (float x : d.params)
      if (!std::isfinite(x)) throw Error(path + ": /window_denoiser has a non-finite weight");
    for (float x : scale)
      if (!(x > 0) || !std::isfinite(x)) throw Error(path + ": /window_denoiser has a scale that is not positive");
    if (m.window_prior.empty() || m.window_prior.length != d.length || m.window_prior.joints != d.joints)
      throw Error(path + ": /window_denoiser needs a window prior of its window length");
    d.scale = Eigen::Map<const Eigen::VectorXf>(scale.data(), Eigen::Index(scale.size()));
    m.window_denoiser = std::move(d);
  }
  if (h.exists("/motion_library")) m.motion_library = MotionLibrary::in_model_file(path);
  return m;
}

}  // namespace nrmf
