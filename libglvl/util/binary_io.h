// Little-endian binary files of numbers, strings and cv::Mat, for glvl's index files.
#pragma once

#include <cstdint>
#include <fstream>
#include <memory>
#include <opencv2/core.hpp>
#include <string>

namespace glvl {

// Writes `path` atomically: into "<path>.partial", renamed to `path` by Close(). A writer
// destroyed before Close() (an exception, a full disk) removes the partial file, so `path` is
// never half written and an older file there stays until the new one is complete.
class BinaryWriter {
 public:
  // Opens "<path>.partial" for writing; throws std::runtime_error naming it when it cannot.
  explicit BinaryWriter(const std::string& path);
  ~BinaryWriter();
  BinaryWriter(const BinaryWriter&) = delete;
  BinaryWriter& operator=(const BinaryWriter&) = delete;
  void WriteU32(std::uint32_t value);
  void WriteI32(std::int32_t value);
  void WriteF64(double value);
  void WriteString(const std::string& text);
  // Any continuous or not matrix: rows, cols, type, then the elements row by row.
  void WriteMat(const cv::Mat& mat);
  // Flushes, checks for write errors and renames the partial file to the path; throws
  // std::runtime_error naming the file (the partial file is then removed).
  void Close();
  // Writes what is buffered to the partial file, so that it can be read while this writer is
  // open (a store that spills to a file it reads back); throws like Close() on a write error.
  void Flush();
  // Bytes written so far, and the file they are in until Close().
  std::uintmax_t Position() { return static_cast<std::uintmax_t>(out_.tellp()); }
  const std::string& partial_path() const { return partial_; }

 private:
  void WriteBytes(const void* data, std::size_t size);
  std::string path_;
  std::string partial_;
  std::ofstream out_;
  bool closed_ = false;
};

// Reads what BinaryWriter wrote. Every read that runs past the end of the file throws
// std::runtime_error naming the file; a string or matrix whose stored size is more than the bytes
// left is refused before anything is allocated, so a damaged file costs no huge allocation.
class BinaryReader {
 public:
  // Throws std::runtime_error naming `path` when it cannot be read.
  explicit BinaryReader(const std::string& path);
  // Reads `bytes` (a part of a file, read by other means), naming `path` in errors.
  BinaryReader(const std::string& path, std::string bytes);
  std::uint32_t ReadU32();
  std::int32_t ReadI32();
  double ReadF64();
  std::string ReadString();
  cv::Mat ReadMat();
  // True when the whole file has been read.
  bool AtEnd();
  // Bytes read so far.
  std::uintmax_t Position() const { return size_ - remaining_; }

 private:
  void ReadBytes(void* data, std::size_t size);
  std::string path_;
  std::unique_ptr<std::istream> in_;
  std::uintmax_t size_ = 0;
  std::uintmax_t remaining_ = 0;  // bytes not read yet
};

// Reads parts of a file by offset (pread), from any thread; the file stays open, so a file saved
// over it by a rename (BinaryWriter) changes nothing for a reader opened before. For stores that
// read their records when asked for them (an index's feature cells and global descriptors).
class PositionalFile {
 public:
  // Throws std::runtime_error naming `path` when it cannot be opened.
  explicit PositionalFile(const std::string& path);
  ~PositionalFile();
  PositionalFile(const PositionalFile&) = delete;
  PositionalFile& operator=(const PositionalFile&) = delete;

  // `size` bytes from `offset`; throws std::runtime_error naming the file when they cannot be
  // read.
  std::string Read(std::uintmax_t offset, std::uintmax_t size) const;
  // The part [offset, offset + size) as a reader, naming the file in errors.
  BinaryReader Reader(std::uintmax_t offset, std::uintmax_t size) const {
    return BinaryReader(path_, Read(offset, size));
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  int fd_ = -1;
};

}  // namespace glvl
