// A saved chain (pipeline::Chain::load, `dnfkit clean --load-chain`): TOML
// settings, the DNF in its own text format and the baselines' weights. A
// chain that loads must save, load and save again to the same file.

#include "dnfkit/pipeline/chain.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace dnfkit;
  const auto file = fuzz::scratch_file(fuzz::bytes(data, size), ".toml");
  const auto chain = fuzz::parsed([&] { return pipeline::Chain::load(file); });
  if (!chain) return 0;
  const auto saved = fuzz::scratch_path("saved.toml"), resaved = fuzz::scratch_path("resaved.toml");
  chain->save(saved);
  pipeline::Chain::load(saved).save(resaved);
  fuzz::check(fuzz::file_text(resaved) == fuzz::file_text(saved), "a loaded chain saves and loads back to the same file");
  return 0;
}
