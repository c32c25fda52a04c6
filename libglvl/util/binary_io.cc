#include "libglvl/util/binary_io.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <system_error>

#include "libglvl/util/check.h"

namespace glvl {
BinaryWriter::BinaryWriter(const std::string& path)
    : path_(path), partial_(path + ".partial"), out_(partial_, std::ios::binary) {
  GLVL_CHECK_IO(out_.good(), "cannot write '" << partial_ << "' (for '" << path << "')");
}

BinaryWriter::~BinaryWriter() {
  if (closed_) return;
  out_.close();
  std::error_code ignored;
  std::filesystem::remove(partial_, ignored);
}

void BinaryWriter::WriteBytes(const void* data, std::size_t size) {
  out_.write(static_cast<const char*>(data), static_cast<std::streamsize>(size));
}

void BinaryWriter::WriteU32(std::uint32_t value) { WriteBytes(&value, sizeof(value)); }
void BinaryWriter::WriteI32(std::int32_t value) { WriteBytes(&value, sizeof(value)); }
void BinaryWriter::WriteF64(double value) { WriteBytes(&value, sizeof(value)); }

void BinaryWriter::WriteString(const std::string& text) {
  WriteU32(static_cast<std::uint32_t>(text.size()));
  WriteBytes(text.data(), text.size());
}

void BinaryWriter::WriteMat(const cv::Mat& mat) {
  GLVL_CHECK(mat.dims <= 2);
  WriteI32(mat.rows);
  WriteI32(mat.cols);
  WriteI32(mat.type());
  for (int r = 0; r < mat.rows; ++r) WriteBytes(mat.ptr(r), mat.cols * mat.elemSize());
}

void BinaryWriter::Flush() {
  out_.flush();
  GLVL_CHECK_IO(out_.good(), "error writing '" << partial_ << "' (disk full?)");
}

void BinaryWriter::Close() {
  out_.flush();
  GLVL_CHECK_IO(out_.good(), "error writing '" << path_ << "' (disk full?)");
  out_.close();
  std::error_code error;
  std::filesystem::rename(partial_, path_, error);
  GLVL_CHECK_IO(!error, "cannot replace '" << path_ << "': " << error.message());
  closed_ = true;
}

BinaryReader::BinaryReader(const std::string& path)
    : path_(path), in_(std::make_unique<std::ifstream>(path, std::ios::binary)) {
  GLVL_CHECK_IO(in_->good(), "cannot read '" << path << "'");
  std::error_code error;
  size_ = std::filesystem::file_size(path, error);
  GLVL_CHECK_IO(!error, "cannot read '" << path << "': " << error.message());
  remaining_ = size_;
}

BinaryReader::BinaryReader(const std::string& path, std::string bytes)
    : path_(path), size_(bytes.size()), remaining_(bytes.size()) {
  in_ = std::make_unique<std::istringstream>(std::move(bytes), std::ios::binary);
}

void BinaryReader::ReadBytes(void* data, std::size_t size) {
  GLVL_CHECK_IO(size <= remaining_, "'" << path_ << "' is truncated or corrupt");
  in_->read(static_cast<char*>(data), static_cast<std::streamsize>(size));
  GLVL_CHECK_IO(in_->gcount() == static_cast<std::streamsize>(size),
                "'" << path_ << "' is truncated or corrupt");
  remaining_ -= size;
}

std::uint32_t BinaryReader::ReadU32() {
  std::uint32_t value = 0;
  ReadBytes(&value, sizeof(value));
  return value;
}

std::int32_t BinaryReader::ReadI32() {
  std::int32_t value = 0;
  ReadBytes(&value, sizeof(value));
  return value;
}

double BinaryReader::ReadF64() {
  double value = 0;
  ReadBytes(&value, sizeof(value));
  return value;
}

std::string BinaryReader::ReadString() {
  const std::uint32_t size = ReadU32();
  GLVL_CHECK_IO(size <= remaining_, "'" << path_ << "' is truncated or corrupt (a string of "
                                          << size << " bytes, " << remaining_ << " left)");
  std::string text(size, '\0');
  ReadBytes(text.data(), size);
  return text;
}

cv::Mat BinaryReader::ReadMat() {
  const int rows = ReadI32(), cols = ReadI32(), type = ReadI32();
  GLVL_CHECK_IO(rows >= 0 && cols >= 0 && type >= 0 && type < CV_MAKETYPE(CV_DEPTH_MAX, 4),
                "'" << path_ << "' is corrupt (a matrix of " << rows << " x " << cols
                    << ", type " << type << ")");
  const std::uintmax_t row_bytes = std::uintmax_t(cols) * CV_ELEM_SIZE(type);  // < 2^37
  GLVL_CHECK_IO(rows == 0 || row_bytes <= remaining_ / std::uintmax_t(rows),
                "'" << path_ << "' is truncated or corrupt (a matrix of " << rows << " x " << cols
                    << " of " << CV_ELEM_SIZE(type) << " bytes, " << remaining_ << " bytes left)");
  cv::Mat mat(rows, cols, type);
  if (mat.total() > 0) ReadBytes(mat.data, mat.total() * mat.elemSize());
  return mat;
}

bool BinaryReader::AtEnd() { return in_->peek() == std::char_traits<char>::eof(); }

PositionalFile::PositionalFile(const std::string& path) : path_(path) {
  fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  GLVL_CHECK_IO(fd_ >= 0, "cannot read '" << path << "': " << std::strerror(errno));
}

PositionalFile::~PositionalFile() { ::close(fd_); }

std::string PositionalFile::Read(std::uintmax_t offset, std::uintmax_t size) const {
  std::string bytes(size, '\0');
  std::uintmax_t done = 0;
  while (done < size) {
    const ssize_t got =
        ::pread(fd_, bytes.data() + done, size - done, static_cast<off_t>(offset + done));
    if (got < 0 && errno == EINTR) continue;
    GLVL_CHECK_IO(got > 0, "'" << path_ << "' is truncated or unreadable ("
                               << (got < 0 ? std::strerror(errno) : "end of file") << ")");
    done += static_cast<std::uintmax_t>(got);
  }
  return bytes;
}

}  // namespace glvl
