#pragma once
// A recording file as a recording::ByteSource: plain POSIX reads, sequential access advised.
#include <string>

#include "core/recording/recording_reader.hpp"

namespace respgate {

class FileByteSource final : public recording::ByteSource {
 public:
  // Throws std::runtime_error naming the path and the reason when the file cannot be opened.
  explicit FileByteSource(const std::string& path);
  ~FileByteSource() override;
  FileByteSource(const FileByteSource&) = delete;
  FileByteSource& operator=(const FileByteSource&) = delete;

  // Returns 0 at the end of the file and on a read error (error() then says which).
  std::size_t read(std::uint8_t* dst, std::size_t size) override;
  [[nodiscard]] const std::string& error() const { return error_; }

 private:
  int fd_ = -1;
  std::string path_;
  std::string error_;
};

}  // namespace respgate
