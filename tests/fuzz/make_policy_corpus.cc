// Writes the seed corpus of fuzz_policy with the project's own serialiser (SavePolicy): tiny
// valid policies (hidden sizes 4, so each file is a few KB and a load takes milliseconds) of
// each encoder and pooling, and hostile variants of them, one per check of LoadPolicy.
//   cmake --build build-fuzz --target make_policy_corpus
//   build-fuzz/tests/fuzz/make_policy_corpus tests/fuzz/corpus/fuzz_policy
// tests/learning/fuzz_corpus_test.cc loads every file and expects the outcome named there.
#include "learning/policy_net.h"
#include "tests/fuzz/zip_crc.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <string>

namespace {

using vp::learning::EncoderKind;
using vp::learning::NetConfig;
using vp::learning::Pooling;
using vp::learning::PolicyNet;

std::filesystem::path dir;

NetConfig Tiny(EncoderKind encoder, Pooling pooling) {
  NetConfig c;
  c.encoder = encoder;
  c.pooling = pooling;
  c.hidden1 = 4;
  c.hidden2 = 4;
  c.embedding = 2;
  c.nno_k = 2;
  return c;
}

torch::Tensor Named(PolicyNet& net, const std::string& key) {
  for (auto& b : net->named_buffers()) if (b.key() == key) return b.value();
  for (auto& p : net->named_parameters()) if (p.key() == key) return p.value();
  throw std::runtime_error("no tensor " + key);
}

// A tiny net with non-trivial input statistics, edited by `edit`, saved as `name`.
std::string Save(const std::string& name, const NetConfig& c,
                 const std::function<void(PolicyNet&)>& edit = {}) {
  torch::manual_seed(1);
  PolicyNet net(c);
  vp::core::Observation obs;
  obs.Clear();
  for (int a = 0; a < 2; ++a) {
    obs.agent_uav.push_back(a);
    for (int f = 0; f < vp::core::kEgoFeatures; ++f) obs.ego.push_back(0.1f * float(f - a));
    for (int f = 0; f < vp::core::kEntityFeatures; ++f) obs.entities.push_back(0.2f * float(f + a));
    obs.entity_offset.push_back(obs.entity_offset.back() + 1);
    ++obs.num_agents;
  }
  net->UpdateNormalizer(vp::learning::MakeBatch(obs));
  if (edit) {
    torch::NoGradGuard no_grad;
    edit(net);
  }
  const std::string path = (dir / name).string();
  vp::learning::SavePolicy(net, path);
  return path;
}

std::string Read(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

void Write(const std::string& name, const std::string& bytes) {
  std::ofstream((dir / name).string(), std::ios::binary | std::ios::trunc) << bytes;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_policy_corpus <directory>\n");
    return 2;
  }
  dir = argv[1];
  std::filesystem::create_directories(dir);
  torch::set_num_threads(1);
  const NetConfig mean = Tiny(EncoderKind::kDeepSet, Pooling::kMean);
  // Valid policies.
  const std::string good = Save("dream_mean.pt", mean);
  Save("dream_max.pt", Tiny(EncoderKind::kDeepSet, Pooling::kMax));
  Save("nno_k2.pt", Tiny(EncoderKind::kNno, Pooling::kMean));
  // Architecture records out of range (refused before any layer is built).
  auto arch = [](int index, std::int64_t v) {
    return [index, v](PolicyNet& n) { Named(n, "arch")[index].fill_(v); };
  };
  Save("bad_arch_version.pt", mean, arch(0, 2));
  Save("bad_arch_embedding.pt", mean, arch(5, 0));
  Save("bad_arch_hidden1.pt", mean, arch(3, 1 << 20));
  Save("bad_arch_features.pt", mean, arch(7, 3));
  Save("bad_arch_sensing_range.pt", mean, [](PolicyNet& n) { Named(n, "arch_real")[0].fill_(-1.0); });
  // Tensors that do not fit the record or hold bad values.
  Save("bad_shape.pt", mean, [](PolicyNet& n) {
    torch::Tensor w = Named(n, "phi.4.weight");
    w.set_(torch::zeros({3, w.size(1)}));
  });
  Save("bad_nan.pt", mean, [](PolicyNet& n) { Named(n, "actor.0.weight")[0][0] = NAN; });
  Save("bad_variance.pt", mean, [](PolicyNet& n) { Named(n, "ent_var")[1] = -1.0; });
  // A LibTorch archive that is not a policy (one tensor, no architecture record).
  torch::save(torch::ones({2}), (dir / "bad_not_policy.pt").string());
  // Corrupt containers: one flipped byte in a stored weight (CRC-32), cut in half, not a zip.
  std::string bytes = Read(good);
  const std::string marker = "archive/data/1";  // a local header name; its data follow it
  const auto at = bytes.find(marker);
  if (at == std::string::npos) {
    std::fprintf(stderr, "make_policy_corpus: no record %s in %s\n", marker.c_str(), good.c_str());
    return 1;
  }
  std::string flipped = bytes;
  const auto data = bytes.find_first_not_of('Z', at + marker.size() + 4);  // past the padding
  flipped[data] = static_cast<char>(flipped[data] ^ 0x01);
  Write("bad_crc.pt", flipped);
  Write("bad_truncated.pt", bytes.substr(0, bytes.size() / 2));
  Write("bad_not_zip.pt", "not a policy\n");
  // The pickle's first memo store (BINPUT 1 after the string 'log_std') made a LONG_BINPUT of
  // index 2^30, CRC repaired: LibTorch's unpickler would grow its memo to 2^30 entries (16 GB).
  std::string memo = bytes;
  const auto put = memo.find(std::string("log_std") + "q\x01");
  if (put == std::string::npos) {
    std::fprintf(stderr, "make_policy_corpus: no BINPUT after 'log_std' in %s\n", good.c_str());
    return 1;
  }
  memo.replace(put + 7, 5, std::string("r\x00\x00\x00\x40", 5));
  vp::fuzz::RepairStoredCrcs(&memo);
  Write("bad_memo_index.pt", memo);
  // The pickle's start (GLOBAL, BINPUT 0, EMPTY_TUPLE, NEWOBJ) rewritten in as many bytes to
  // GLOBAL, EMPTY_TUPLE, MARK, NEWOBJ, TUPLE: NEWOBJ pops the two values below the MARK, so the
  // TUPLE's MARK lies above the stack.
  std::string mark = bytes;
  const std::string head = std::string("\x80\x02") + "c__torch__\nModule\n";
  const auto pkl = mark.find(head + "q\x00)\x81");
  if (pkl == std::string::npos) {
    std::fprintf(stderr, "make_policy_corpus: no pickle start in %s\n", good.c_str());
    return 1;
  }
  mark.replace(pkl + head.size(), 4, ")(\x81t");
  vp::fuzz::RepairStoredCrcs(&mark);
  Write("bad_pickle_mark.pt", mark);
  return 0;
}
