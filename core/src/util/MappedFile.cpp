#include "lobe/util/MappedFile.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <utility>

#include "lobe/util/Error.h"

namespace lobe {
namespace {

[[noreturn]] void fail(const std::string& path, const std::string& problem) {
  throw InputError(path + ": " + problem);
}

std::string errnoText() {
  return std::strerror(errno);
}

// madvise needs a page-aligned start; widening the range to whole pages is
// harmless for both hints.
void advise(const std::uint8_t* data, std::size_t size, std::size_t offset, std::size_t length,
            int advice) {
  if (data == nullptr || offset >= size || length == 0) return;
  length = std::min(length, size - offset);
  static const std::size_t page = std::size_t(::sysconf(_SC_PAGESIZE));
  const auto begin = reinterpret_cast<std::uintptr_t>(data) + offset;
  const std::uintptr_t aligned = begin & ~(std::uintptr_t(page) - 1);
  // Only a hint: a failure changes nothing that the caller could act on.
  (void)::madvise(reinterpret_cast<void*>(aligned), length + (begin - aligned), advice);
}

}  // namespace

MappedFile::MappedFile(const std::string& path) : path_(path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) fail(path, "cannot open for reading: " + errnoText());
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    const std::string why = errnoText();
    ::close(fd);
    fail(path, "cannot get the file size: " + why);
  }
  if (!S_ISREG(st.st_mode)) {
    ::close(fd);
    fail(path, "not a regular file");
  }
  size_ = std::size_t(st.st_size);
  if (size_ > 0) {
    void* p = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE, fd, 0);
    if (p == MAP_FAILED) {
      const std::string why = errnoText();
      ::close(fd);
      size_ = 0;
      fail(path, "cannot map " + std::to_string(st.st_size) + " bytes: " + why);
    }
    data_ = static_cast<const std::uint8_t*>(p);
  }
  // The mapping keeps the file's pages reachable; the descriptor is not needed.
  ::close(fd);
}

MappedFile::~MappedFile() {
  if (data_ != nullptr) ::munmap(const_cast<std::uint8_t*>(data_), size_);
}

MappedFile::MappedFile(MappedFile&& other) noexcept
    : path_(std::move(other.path_)),
      data_(std::exchange(other.data_, nullptr)),
      size_(std::exchange(other.size_, 0)) {}

MappedFile& MappedFile::operator=(MappedFile&& other) noexcept {
  if (this != &other) {
    if (data_ != nullptr) ::munmap(const_cast<std::uint8_t*>(data_), size_);
    path_ = std::move(other.path_);
    data_ = std::exchange(other.data_, nullptr);
    size_ = std::exchange(other.size_, 0);
  }
  return *this;
}

void MappedFile::willNeed(std::size_t offset, std::size_t length) const {
  advise(data_, size_, offset, length, MADV_WILLNEED);
}

void MappedFile::dontNeed(std::size_t offset, std::size_t length) const {
  advise(data_, size_, offset, length, MADV_DONTNEED);
}

}  // namespace lobe
