// One training step of the default network (issue 15, "Speed"), the engine's side of the
// comparison with bench/torch_model_peer.py (bench/run_train_step.sh runs both in one go).
//
// A step = zero the gradients, forward + loss + backward of a batch of 8 organs (one sample per
// tape, two tapes in parallel, leaf gradients reduced in tape order), one Adam step (lr 1e-4).
// The loss is the paper's eq. 3 on the vertex displacements against a fixed target per sample
// (the template mapped onto the cloud's ellipsoid). The batch structure (k-NN graphs, attention
// cells) is prepared once, outside the timing, as training caches it across epochs.
//
//   bench_train_step export FILE      writes the batch, its structure, the template hierarchy,
//                                     the initial weights and this engine's first-step loss and
//                                     gradients (the peer's parity check) to FILE
//   bench_train_step time [--threads N] [--steps S] [--warmup W]
//                                     times S steps after W warm-up steps; prints one line of
//                                     key=value (ms_per_step, samples_per_s, peak_rss_mb, ...)
//
// FILE format ("pelvimesh-bench-arrays/1"): a text line with the tag, then per array one text
// line "name dtype rows cols" (dtype f4 | f8 | i4) and rows x cols little-endian values in
// row-major order; a final line "end".
#include <chrono>
#include <ctime>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "autodiff/autodiff.h"
#include "bench/nn_inputs.h"
#include "common/parallel.h"
#include "nn/model/model.h"
#include "optim/optimizer.h"

namespace ad = pm::ad;
namespace nn = pm::nn;
using M = ad::Matrix<float>;

namespace {

constexpr int batch_size = 8, points_per_cloud = 2048;
constexpr double learning_rate = 1e-4;

struct Inputs {
  std::vector<nn::Batch> samples;  // one cloud each
  std::vector<nn::BatchStructure> structures;
  std::vector<M> targets;  // V x 3 displacement per sample
};

Inputs make_inputs(const nn::Model<float>& model) {
  Inputs in;
  pm::Rng rng(7);
  const auto& V = model.hierarchy().levels.front().V;
  for (int s = 0; s < batch_size; ++s) {
    nn::Batch b;
    pm::bench::add_cloud(b, points_per_cloud, pm::bench::cloud_axes(s), s % 4, rng);
    in.structures.push_back(nn::prepare_batch(b, model.config().k, model.config().cells_per_axis));
    in.samples.push_back(std::move(b));
    // Target: the template vertex moved onto the cloud's ellipsoid along its direction.
    const Eigen::RowVector3d axes = pm::bench::cloud_axes(s);
    M d(V.rows(), 3);
    for (Eigen::Index v = 0; v < V.rows(); ++v) {
      const Eigen::RowVector3d u = V.row(v).normalized();
      const double r = 1.0 / std::sqrt((u.array() / axes.array()).square().sum());
      d.row(v) = (r * u - V.row(v)).cast<float>();
    }
    in.targets.push_back(std::move(d));
  }
  return in;
}

// Paper eq. 3 per sample: mean |d_hat - d| + mean (d_hat - d)^2.
ad::Tensor<float> displacement_loss(const ad::Tensor<float>& predicted, const M& target) {
  const ad::Tensor<float> e = predicted - predicted.tape().constant(target);
  return ad::mean(ad::abs(e)) + ad::mean(ad::square(e));
}

class TrainStep {
public:
  TrainStep(nn::Model<float>& model, const Inputs& inputs)
      : model_(model), inputs_(inputs), params_(model.parameters()), adam_(params_, {.lr = learning_rate}) {}

  // Forward + backward of the batch into the parameters' gradients; returns the batch loss.
  double gradients() {
    for (auto* p : params_) p->zero_grad();
    double loss = 0;
    const float weight = 1.0f / static_cast<float>(batch_size);
    for (int s = 0; s < batch_size; s += 2) {
      float part[2] = {0, 0};
      pm::parallel_for(2, 1, [&](std::ptrdiff_t i0, std::ptrdiff_t i1) {
        for (std::ptrdiff_t i = i0; i < i1; ++i) {
          ad::Tape<float>& t = tapes_[i];
          const auto k = static_cast<std::size_t>(s + i);
          t.clear();
          const auto out = model_.forward(t, inputs_.samples[k], inputs_.structures[k]);
          const auto l = displacement_loss(out, inputs_.targets[k]) * weight;
          t.backward(l, ad::LeafGradients::keep_on_tape);
          part[i] = l.item();
        }
      });
      for (ad::Tape<float>& t : tapes_) add_leaf_gradients(t);
      loss += static_cast<double>(part[0]) + static_cast<double>(part[1]);
    }
    return loss;
  }

  double step() {
    const double loss = gradients();
    adam_.step();
    return loss;
  }

private:
  static void add_leaf_gradients(ad::Tape<float>& t) {
    for (std::size_t i = 0; i < t.size(); ++i)
      if (const auto& n = t.node(static_cast<int>(i)); n.leaf && n.needs_grad) n.leaf->grad += n.grad;
  }

  nn::Model<float>& model_;
  const Inputs& inputs_;
  std::vector<ad::Parameter<float>*> params_;
  pm::optim::Adam<float> adam_;
  ad::Tape<float> tapes_[2];
};

// --- export -------------------------------------------------------------------------------

class ArrayWriter {
public:
  explicit ArrayWriter(const std::string& path) : path_(path), out_(path, std::ios::binary) {
    if (!out_) throw std::runtime_error(path + ": cannot open for writing");
    out_ << "pelvimesh-bench-arrays/1\n";
  }
  template <class S, class Derived>
  void write(const std::string& name, const Eigen::MatrixBase<Derived>& m) {
    const Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> r = m.template cast<S>();
    const char* dtype = std::is_same_v<S, float> ? "f4" : std::is_same_v<S, double> ? "f8" : "i4";
    out_ << name << ' ' << dtype << ' ' << r.rows() << ' ' << r.cols() << '\n';
    out_.write(reinterpret_cast<const char*>(r.data()), static_cast<std::streamsize>(r.size() * sizeof(S)));
  }
  void write_ints(const std::string& name, const std::vector<int>& v) {
    write<int>(name, Eigen::Map<const Eigen::VectorXi>(v.data(), static_cast<Eigen::Index>(v.size())));
  }
  void finish() {
    out_ << "end\n";
    out_.close();
    if (!out_) throw std::runtime_error(path_ + ": write failed");
  }

private:
  std::string path_;
  std::ofstream out_;
};

// A list of lists as two int arrays: "<name>.offset" (n + 1) and "<name>.index".
void write_lists(ArrayWriter& w, const std::string& name, const std::vector<std::vector<int>>& lists) {
  std::vector<int> offset{0}, index;
  for (const auto& l : lists) index.insert(index.end(), l.begin(), l.end()), offset.push_back(static_cast<int>(index.size()));
  w.write_ints(name + ".offset", offset);
  w.write_ints(name + ".index", index);
}

void export_inputs(const std::string& path) {
  nn::Model<float> model(nn::ModelConfig{}, nn::icosphere_template());
  const Inputs in = make_inputs(model);
  const std::string tmp = path + ".tmp";
  ArrayWriter w(tmp);
  const nn::ModelConfig& c = model.config();
  w.write<int>("config", Eigen::RowVector<int, 7>(c.num_organs, c.k, c.cells_per_axis, c.point_width, c.template_width,
                                                   c.heads, c.num_levels()));
  w.write<int>("config.unet_widths", Eigen::Map<const Eigen::RowVectorXi>(c.unet_widths.data(), c.num_levels()));
  w.write<double>("config.sigma_factor", Eigen::Map<const Eigen::RowVectorXd>(c.sigma_factor.data(), c.num_levels()));
  w.write<double>("config.head_init_scale", Eigen::Matrix<double, 1, 1>(c.head_init_scale));
  const nn::TemplateHierarchy& h = model.hierarchy();
  for (std::size_t l = 0; l < h.levels.size(); ++l) {
    const std::string L = "template." + std::to_string(l);
    w.write<double>(L + ".V", h.levels[l].V);
    w.write<int>(L + ".edges", h.levels[l].edges);
    if (l + 1 < h.levels.size()) {
      write_lists(w, L + ".pool", h.pool[l]);
      write_lists(w, L + ".unpool", h.unpool[l]);
    }
  }
  for (int s = 0; s < batch_size; ++s) {
    const std::string S = "sample." + std::to_string(s);
    const nn::Batch& b = in.samples[s];
    const nn::BatchStructure& st = in.structures[s];
    w.write<double>(S + ".points", b.points);
    w.write<double>(S + ".normals", b.normals);
    w.write<int>(S + ".organ", Eigen::Matrix<int, 1, 1>(b.organ[0]));
    w.write_ints(S + ".knn.offset", st.knn.offset);
    w.write_ints(S + ".knn.source", st.knn.source);
    w.write_ints(S + ".cell_of_point", st.cell_of_point);
    w.write<double>(S + ".cell_centres", st.cell_centres);
    w.write<float>(S + ".target", in.targets[s]);
  }
  for (const auto* p : model.parameters()) w.write<float>("weight." + p->name, p->value);
  // Reference values of this engine: sample 0's output, the first step's loss and gradients.
  {
    ad::Tape<float> t;
    w.write<float>("reference.output0", model.forward(t, in.samples[0], in.structures[0]).value());
  }
  TrainStep step(model, in);
  const double loss = step.gradients();
  w.write<double>("reference.loss", Eigen::Matrix<double, 1, 1>(loss));
  for (const auto* p : model.parameters()) w.write<float>("reference.grad." + p->name, p->grad);
  w.finish();
  std::filesystem::rename(tmp, path);
  std::printf("wrote %s: %d samples, %zu parameters, first-step loss %.6f\n", path.c_str(), batch_size,
              model.parameter_count(), loss);
}

// --- timing -------------------------------------------------------------------------------

void time_steps(int threads, int steps, int warmup) {
  pm::ThreadLimit limit(threads);
  const double rss_start = pm::bench::peak_rss_mb();
  nn::Model<float> model(nn::ModelConfig{}, nn::icosphere_template());
  const Inputs in = make_inputs(model);
  TrainStep step(model, in);
  double first = 0, last = 0;
  for (int i = 0; i < warmup; ++i) first = step.step();
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  const std::clock_t c0 = std::clock();
  for (int i = 0; i < steps; ++i) last = step.step();
  const double seconds = std::chrono::duration<double>(clock::now() - t0).count();
  const double cpu = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
  std::printf("engine=pelvimesh threads=%d steps=%d ms_per_step=%.1f cpu_ms_per_step=%.1f samples_per_s=%.1f peak_rss_mb=%.0f "
              "rss_before_model_mb=%.0f params=%zu loss_first=%.6f loss_last=%.6f\n",
              threads, steps, 1e3 * seconds / steps, 1e3 * cpu / steps, batch_size * steps / seconds, pm::bench::peak_rss_mb(), rss_start,
              model.parameter_count(), first, last);
}

int usage() {
  std::fprintf(stderr, "usage: bench_train_step export FILE | time [--threads N] [--steps S] [--warmup W]\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) return usage();
  const std::string mode = argv[1];
  try {
    if (mode == "export" && argc == 3) {
      export_inputs(argv[2]);
      return 0;
    }
    if (mode != "time") return usage();
    int threads = 2, steps = 5, warmup = 1;
    for (int i = 2; i < argc; i += 2) {
      if (i + 1 >= argc) return usage();
      const std::string key = argv[i];
      const int value = std::atoi(argv[i + 1]);
      if (value < (key == "--warmup" ? 0 : 1)) return usage();
      if (key == "--threads") threads = value;
      else if (key == "--steps") steps = value;
      else if (key == "--warmup") warmup = value;
      else return usage();
    }
    time_steps(threads, steps, warmup);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_train_step: %s\n", e.what());
    return 1;
  }
  return 0;
}
