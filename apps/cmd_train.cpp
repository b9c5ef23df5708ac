// gvio train --data DIR[,DIR..] --model XS|S --out DIR --iters N [--batch B] [--crop HxW]
//            [--lr X] [--resume] [--init FILE.safetensors] [--threads T] [--net-iters K]
//            [--val DIR[,DIR..]] [--checkpoint-every S] [--seed S]
//   Trains SEA-RAFT (gvio/learned) on left -> right stereo pairs of simulated sequences
//   (`gvio sim --truth`) with the official loss, optimizer and schedule (docs/learned.md).
//   Writes OUT/weights.safetensors (official names: gvio flow, searaft.weights),
//   OUT/checkpoint.safetensors (+ AdamW state and step: --resume continues exactly),
//   OUT/train_log.csv (one row a step) and OUT/val_log.csv (held-out EPE at each checkpoint).
#include <ATen/Parallel.h>

#include <cctype>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <stdexcept>
#include <sstream>
#include <string>
#include <vector>

#include "apps/commands.hpp"
#include "gvio/learned/searaft_trainer.hpp"
#include "gvio/learned/torch_runtime.hpp"

namespace gvio::cli {
namespace {

namespace fs = std::filesystem;

struct TrainRequest {
  std::string data, val, out, init, crop = "256x320", model = "XS";
  int iters = 0, batch = 2, threads = 1, net_iters = 4, val_frames = 8;
  double lr = 4e-4, checkpoint_every = 300;
  uint64_t seed = 1;
  bool resume = false;
};

std::vector<std::string> splitList(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string item; std::getline(ss, item, ',');)
    if (!item.empty()) out.push_back(item);
  return out;
}

std::string hms(double s) {
  const long t = static_cast<long>(s);
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%ldh%02ldm%02lds", t / 3600, (t / 60) % 60, t % 60);
  return buf;
}

double meanValEpe(searaft::Trainer& tr, const std::vector<searaft::StereoSample>& val) {
  double s = 0;
  for (const auto& b : val) s += tr.evalEpe(b);
  return val.empty() ? 0.0 : s / static_cast<double>(val.size());
}

searaft::TrainOptions optionsOf(const TrainRequest& q) {
  searaft::TrainOptions o;
  o.model = q.model;
  o.steps = q.iters;
  o.batch = q.batch;
  o.net_iters = q.net_iters;
  o.lr = q.lr;
  o.seed = q.seed;
  if (std::sscanf(q.crop.c_str(), "%dx%d", &o.aug.crop_h, &o.aug.crop_w) != 2)
    throw std::invalid_argument("gvio train: --crop '" + q.crop + "' is not HxW");
  return o;
}

// Held-out pairs drawn once (fixed generator, no photometric changes).
std::vector<searaft::StereoSample> heldOut(const TrainRequest& q, searaft::AugmentOptions va) {
  std::vector<searaft::StereoSample> val;
  if (q.val.empty()) return val;
  const searaft::StereoDataset vd(splitList(q.val));
  va.photo_prob = 0, va.noise_max = 0, va.eraser_prob = 0;
  std::mt19937_64 rng(12345);
  for (int i = 0; i < q.val_frames; ++i) val.push_back(vd.batch(1, va, rng));
  return val;
}

int runTrain(const TrainRequest& q) {
  const searaft::TrainOptions o = optionsOf(q);
  searaft::configureTorchRuntime(q.threads);  // process-wide: the application's to set
  const searaft::StereoDataset data(splitList(q.data));
  searaft::Trainer tr(o);
  fs::create_directories(q.out);
  const fs::path ckpt = fs::path(q.out) / "checkpoint.safetensors";
  if (q.resume) {
    if (!fs::exists(ckpt)) throw std::runtime_error("gvio train: --resume but no " + ckpt.string());
    tr.loadCheckpoint(ckpt.string());
  } else if (!q.init.empty()) {
    tr.net().load(SafetensorsFile::read(q.init));
  }
  const std::vector<searaft::StereoSample> val = heldOut(q, o.aug);
  std::printf(
      "gvio train: model %s, %zu sequence(s), %zu frames, batch %d, crop %dx%d, %d refinement(s), "
      "step %d of %d, %d thread(s)\n",
      q.model.c_str(), data.numSequences(), data.numFrames(), q.batch, o.aug.crop_h, o.aug.crop_w,
      q.net_iters, tr.step(), q.iters, at::get_num_threads());
  const bool fresh_log = !q.resume || !fs::exists(fs::path(q.out) / "train_log.csv");
  std::ofstream log(fs::path(q.out) / "train_log.csv", fresh_log ? std::ios::trunc : std::ios::app);
  std::ofstream vlog(fs::path(q.out) / "val_log.csv", fresh_log ? std::ios::trunc : std::ios::app);
  if (fresh_log) {
    log << "step,loss,epe_px,lr,grad_norm,valid_share,step_s,skipped\n";
    vlog << "step,val_epe_px,elapsed_s\n";
  }
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  auto last_ckpt = t0;
  double avg_step = 0;
  auto checkpoint = [&] {
    tr.saveCheckpoint(ckpt.string());
    tr.saveWeights((fs::path(q.out) / "weights.safetensors").string());
    const double elapsed = std::chrono::duration<double>(clock::now() - t0).count();
    if (!val.empty()) {
      const double e = meanValEpe(tr, val);
      vlog << tr.step() << "," << e << "," << elapsed << "\n" << std::flush;
      std::printf("  checkpoint at step %d: held-out EPE %.3f px\n", tr.step(), e);
    }
    last_ckpt = clock::now();
  };
  while (tr.step() < q.iters) {
    const auto ts = clock::now();
    const int step = tr.step();
    const searaft::StereoSample b = tr.drawBatch(data);
    const searaft::StepStats st = tr.train(b);
    const double dt = std::chrono::duration<double>(clock::now() - ts).count();
    avg_step = avg_step == 0 ? dt : 0.95 * avg_step + 0.05 * dt;
    log << step << "," << st.loss << "," << st.epe << "," << st.lr << "," << st.grad_norm << ","
        << st.valid_share << "," << dt << "," << st.skipped << "\n"
        << std::flush;
    if (step % 10 == 0 || step + 1 == q.iters)
      std::printf("step %d/%d  loss %.4f  EPE %.3f px  lr %.2e  %.2f s/step  %s left%s\n", step + 1,
                  q.iters, st.loss, st.epe, st.lr, avg_step,
                  hms(avg_step * (q.iters - step - 1)).c_str(),
                  st.skipped ? "  (skipped: non-finite)" : "");
    std::fflush(stdout);
    if (std::chrono::duration<double>(clock::now() - last_ckpt).count() >= q.checkpoint_every)
      checkpoint();
  }
  checkpoint();
  std::printf(
      "gvio train: done, %d steps; wrote %s/{weights.safetensors,checkpoint.safetensors,"
      "train_log.csv,val_log.csv}\n",
      tr.step(), q.out.c_str());
  return 0;
}

}  // namespace

void addTrain(CLI::App& app, ExitCode* rc) {
  auto q = std::make_shared<TrainRequest>();
  CLI::App* c =
      app.add_subcommand("train", "train SEA-RAFT on simulated stereo pairs (gvio sim --truth)");
  c->add_option("--data", q->data, "training sequences, comma-separated (gvio sim --truth output)")
      ->required();
  c->add_option("--model", q->model, "XS | S")->check(CLI::IsMember({"XS", "S", "xs", "s"}));
  c->add_option("--out", q->out, "output folder (weights, checkpoint, logs)")->required();
  c->add_option("--iters", q->iters, "optimizer steps in all (the schedule's length)")
      ->required()
      ->check(CLI::Range(1, 100000000));
  c->add_option("--batch", q->batch, "pairs per step")->check(CLI::Range(1, 256));
  c->add_option("--crop", q->crop, "training crop HxW (multiples of 8, >= 128)");
  c->add_option("--lr", q->lr, "peak learning rate of the one-cycle schedule");
  c->add_flag("--resume", q->resume, "continue from OUT/checkpoint.safetensors");
  c->add_option("--init", q->init, "start from these weights (e.g. an official checkpoint)");
  c->add_option("--threads", q->threads, "LibTorch threads");
  c->add_option("--net-iters", q->net_iters, "refinement iterations per forward (official 4)")
      ->check(CLI::Range(0, 32));
  c->add_option("--val", q->val, "held-out sequences: EPE at each checkpoint");
  c->add_option("--val-frames", q->val_frames, "held-out pairs drawn once");
  c->add_option("--checkpoint-every", q->checkpoint_every, "seconds between checkpoints");
  c->add_option("--seed", q->seed, "initialisation and batch-draw seed");
  c->callback([q, rc] {
    for (char& ch : q->model) ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
    rc->value = runTrain(*q);
  });
}

}  // namespace gvio::cli
