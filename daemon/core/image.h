#pragma once
// A dense, row-major, 64-byte aligned 2-D array. Rows are contiguous (stride == width),
// so a plane can be handed to ZeroMQ or a file writer as one block without copies.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <new>
#include <span>

namespace polar {

inline constexpr std::size_t kImageAlignment = 64;

template <typename T> class Image {
public:
  Image() = default;
  Image(int width, int height) { resize(width, height); }
  Image(int width, int height, T fill) : Image(width, height) {
    for (auto &v : span())
      v = fill;
  }
  Image(const Image &other) : Image(other.width_, other.height_) {
    std::copy(other.data(), other.data() + other.size(), data());
  }
  Image &operator=(const Image &other) {
    if (this != &other) {
      resize(other.width_, other.height_);
      std::copy(other.data(), other.data() + other.size(), data());
    }
    return *this;
  }
  Image(Image &&) noexcept = default;
  Image &operator=(Image &&) noexcept = default;

  // Reallocates only when the element count grows; contents are unspecified after.
  void resize(int width, int height) {
    const std::size_t n = std::size_t(width) * std::size_t(height);
    if (n > capacity_) {
      const std::size_t bytes = (n * sizeof(T) + kImageAlignment - 1) / kImageAlignment * kImageAlignment;
      data_.reset(static_cast<T *>(std::aligned_alloc(kImageAlignment, bytes ? bytes : kImageAlignment)));
      if (!data_)
        throw std::bad_alloc();
      capacity_ = n;
    }
    width_ = width;
    height_ = height;
  }

  int width() const { return width_; }
  int height() const { return height_; }
  std::size_t size() const { return std::size_t(width_) * std::size_t(height_); }
  bool empty() const { return size() == 0; }
  std::size_t bytes() const { return size() * sizeof(T); }

  T *data() { return data_.get(); }
  const T *data() const { return data_.get(); }
  T *row(int y) { return data() + std::size_t(y) * width_; }
  const T *row(int y) const { return data() + std::size_t(y) * width_; }
  T &at(int x, int y) { return row(y)[x]; }
  const T &at(int x, int y) const { return row(y)[x]; }
  std::span<T> span() { return {data(), size()}; }
  std::span<const T> span() const { return {data(), size()}; }

private:
  struct Free {
    void operator()(T *p) const { std::free(p); }
  };
  std::unique_ptr<T, Free> data_;
  std::size_t capacity_ = 0;
  int width_ = 0;
  int height_ = 0;
};

using ImageF = Image<float>;
using ImageU16 = Image<std::uint16_t>;
using ImageU8 = Image<std::uint8_t>;

} // namespace polar
