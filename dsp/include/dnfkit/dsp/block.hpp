#pragma once
// Span-based block calls shared by every single-input streaming block: a
// block provides `T filter(T)`; these run it over a buffer.

#include <cstddef>
#include <span>
#include <stdexcept>
#include <string>

namespace dnfkit::dsp {

template <class Block, class T>
void filter_block(Block& block, std::span<const T> in, std::span<T> out) {
  if (in.size() != out.size()) {
    throw std::invalid_argument("filter: output span has " + std::to_string(out.size()) +
                                " samples but input has " + std::to_string(in.size()));
  }
  for (std::size_t i = 0; i < in.size(); ++i) out[i] = block.filter(in[i]);
}

template <class Block, class T>
void filter_block_in_place(Block& block, std::span<T> inout) noexcept {
  for (auto& x : inout) x = block.filter(x);
}

}  // namespace dnfkit::dsp
