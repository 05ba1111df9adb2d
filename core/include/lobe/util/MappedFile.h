#pragma once
// A read-only memory mapping of a whole file (RAII). Pages are loaded on
// demand by the kernel and are not counted against the memory budget of the
// store builder; they can be evicted at any time.

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

namespace lobe {

class MappedFile {
 public:
  MappedFile() = default;
  // Throws lobe::InputError("<path>: <problem>") if the file is missing,
  // not a regular file, or cannot be mapped. An empty file maps to an empty span.
  explicit MappedFile(const std::string& path);
  ~MappedFile();
  MappedFile(MappedFile&& other) noexcept;
  MappedFile& operator=(MappedFile&& other) noexcept;
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;

  std::span<const std::uint8_t> bytes() const { return {data_, size_}; }
  const std::uint8_t* data() const { return data_; }
  std::size_t size() const { return size_; }
  const std::string& path() const { return path_; }

  // Tells the kernel the given range will be read soon / is no longer needed.
  void willNeed(std::size_t offset, std::size_t length) const;
  void dontNeed(std::size_t offset, std::size_t length) const;

 private:
  std::string path_;
  const std::uint8_t* data_ = nullptr;
  std::size_t size_ = 0;
};

}  // namespace lobe
