#include "libglvl/retrieval/feature_cells.h"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <opencv2/imgproc.hpp>

#include "libglvl/util/check.h"

namespace glvl {

namespace {

bool InExtent(const cv::Point2f& p, const cv::Rect& window) {
  return p.x >= window.x - 0.5 && p.x < window.x + window.width - 0.5 && p.y >= window.y - 0.5 &&
         p.y < window.y + window.height - 0.5;
}

}  // namespace

cv::Mat KeypointsToMat(const std::vector<cv::KeyPoint>& keypoints) {
  cv::Mat mat(static_cast<int>(keypoints.size()), 6, CV_32F);
  for (int i = 0; i < mat.rows; ++i) {
    const cv::KeyPoint& k = keypoints[i];
    float* row = mat.ptr<float>(i);
    row[0] = k.pt.x, row[1] = k.pt.y, row[2] = k.size, row[3] = k.angle, row[4] = k.response;
    row[5] = static_cast<float>(k.octave);
  }
  return mat;
}

namespace {

// One cell's features (its keypoints and compact descriptors), as ReadCellFeatures() reads them:
// the record of an index file, a shard and a spill file alike.
void WriteCellFeatures(BinaryWriter* out, const FeatureCells::Cell& cell) {
  out->WriteMat(KeypointsToMat(cell.keypoints));
  cell.descriptors.Save(out);
}

}  // namespace

std::vector<cv::KeyPoint> MatToKeypoints(const cv::Mat& mat) {
  std::vector<cv::KeyPoint> keypoints(mat.rows);
  for (int i = 0; i < mat.rows; ++i) {
    const float* row = mat.ptr<float>(i);
    keypoints[i] =
        cv::KeyPoint(row[0], row[1], row[2], row[3], row[4], cv::saturate_cast<int>(row[5]));
  }
  return keypoints;
}

FeatureCells::FeatureCells(cv::Size map_size, int side, int margin_px, DescriptorNorm norm,
                           DescriptorPrecision precision)
    : layout_(Layout::kGrid),
      map_size_(map_size),
      side_(side),
      margin_px_(margin_px),
      norm_(norm),
      precision_(precision) {
  GLVL_CHECK_ARG(side > 0 && margin_px > 0 && map_size.width > 0 && map_size.height > 0,
                 "FeatureCells: cells of " << side << " px with " << margin_px
                                           << " px of margin over a " << map_size.width << " x "
                                           << map_size.height << " px map");
  cols_ = (map_size.width + side - 1) / side;
  const int rows = (map_size.height + side - 1) / side;
  cells_.resize(static_cast<std::size_t>(cols_) * rows);
  counts_.resize(cells_.size());
  for (Cell& cell : cells_) cell.descriptors = CompactDescriptors(cv::Mat(), norm);
}

FeatureCells::FeatureCells(cv::Size map_size, std::vector<cv::Rect> windows, DescriptorNorm norm,
                           DescriptorPrecision precision)
    : layout_(Layout::kPatches),
      map_size_(map_size),
      windows_(std::move(windows)),
      norm_(norm),
      precision_(precision) {
  cells_.resize(windows_.size());
  counts_.resize(cells_.size());
  for (Cell& cell : cells_) cell.descriptors = CompactDescriptors(cv::Mat(), norm);
}

cv::Rect FeatureCells::Window(std::size_t i) const {
  if (layout_ == Layout::kPatches) return windows_[i];
  const int col = static_cast<int>(i % cols_), row = static_cast<int>(i / cols_);
  return cv::Rect(col * side_, row * side_, side_, side_) & cv::Rect(cv::Point(), map_size_);
}

std::vector<std::size_t> FeatureCells::Overlapping(const cv::Rect& window) const {
  GLVL_CHECK(layout_ == Layout::kGrid);
  std::vector<std::size_t> cells;
  const cv::Rect on_map = window & cv::Rect(cv::Point(), map_size_);
  if (on_map.empty()) return cells;
  for (int row = on_map.y / side_; row <= (on_map.br().y - 1) / side_; ++row) {
    for (int col = on_map.x / side_; col <= (on_map.br().x - 1) / side_; ++col) {
      cells.push_back(static_cast<std::size_t>(row) * cols_ + col);
    }
  }
  return cells;
}

FeatureCells::Cell FeatureCells::Detect(std::size_t i, const GeoMap& map,
                                        const IndexGeometry& geometry, const Detector& detector,
                                        cv::Mat* gray) const {
  GLVL_CHECK_ARG(detector.Norm() == norm_, "FeatureCells: a " << DescriptorNormName(norm_)
                                                              << " store given detector '"
                                                              << detector.Name() << "'");
  Cell cell;
  cell.descriptors = CompactDescriptors(cv::Mat(), norm_);
  if (gray) *gray = cv::Mat();
  const cv::Rect window = Window(i);
  if (!map.MayHaveData(window)) return cell;
  const int margin = static_cast<int>(std::ceil(margin_px_ * geometry.scale()));
  const cv::Rect read_window =
      cv::Rect(window.x - margin, window.y - margin, window.width + 2 * margin,
               window.height + 2 * margin) &
      cv::Rect(cv::Point(), map_size_);
  const MapPatch pixels = map.Read(read_window, geometry.ReadSize(read_window));
  const cv::Rect core = geometry.ReadPixelsOf(window, read_window);
  const cv::Rect data = cv::boundingRect(pixels.mask(core));
  if (data.empty()) return cell;
  // The data's bounding box in map pixels: the map pixels its read pixels cover, in the cell.
  const double sx = static_cast<double>(read_window.width) / pixels.mask.cols;
  const double sy = static_cast<double>(read_window.height) / pixels.mask.rows;
  const cv::Point top_left(read_window.x + static_cast<int>(std::floor((core.x + data.x) * sx)),
                           read_window.y + static_cast<int>(std::floor((core.y + data.y) * sy)));
  const cv::Point bottom_right(
      read_window.x + static_cast<int>(std::ceil((core.x + data.br().x) * sx)),
      read_window.y + static_cast<int>(std::ceil((core.y + data.br().y) * sy)));
  cell.data = cv::Rect(top_left, bottom_right) & window;
  // Off the valid area's edge, where the mask boundary makes corners, and in the cell proper.
  cv::Mat eroded;
  cv::erode(pixels.mask, eroded, cv::Mat(), cv::Point(-1, -1), 2);
  cv::Mat mask = cv::Mat::zeros(eroded.size(), CV_8U);
  eroded(core).copyTo(mask(core));
  const cv::Mat pixels_gray = pixels.Gray();
  if (gray) *gray = pixels_gray;
  Features features = detector.Detect(pixels_gray, mask);
  geometry.ToMapPixels(read_window, &features.keypoints);
  cell.keypoints = std::move(features.keypoints);
  cell.descriptors = CompactDescriptors(features.descriptors, norm_, precision_);
  return cell;
}

const FeatureCells::Cell& FeatureCells::Held(std::size_t i, std::vector<Cell>* fetched) const {
  if (!InFile(i)) return cells_[i];
  fetched->push_back(Fetch(i));
  return fetched->back();
}

bool FeatureCells::HasData(const cv::Rect& window) const {
  for (std::size_t i : Overlapping(window)) {
    if (!(cells_[i].data & window).empty()) return true;
  }
  return false;
}

Features FeatureCells::Gather(const cv::Rect& window) const {
  struct Item {
    const cv::KeyPoint* keypoint;
    const CompactDescriptors* descriptors;
    int row;
  };
  std::vector<Item> items;
  int cols = 0;
  const std::vector<std::size_t> overlapping = Overlapping(window);
  std::vector<Cell> fetched;
  fetched.reserve(overlapping.size());  // Held() keeps references into it
  for (std::size_t i : overlapping) {
    const Cell& cell = Held(i, &fetched);
    if (cell.descriptors.rows() > 0) cols = cell.descriptors.cols();
    for (std::size_t k = 0; k < cell.keypoints.size(); ++k) {
      if (InExtent(cell.keypoints[k].pt, window)) {
        items.push_back({&cell.keypoints[k], &cell.descriptors, static_cast<int>(k)});
      }
    }
  }
  std::sort(items.begin(), items.end(), [](const Item& a, const Item& b) {
    return StrongerKeypoint(*a.keypoint, *b.keypoint);
  });
  Features features;
  features.norm = norm_;
  features.extent = WindowExtent(window);
  features.descriptors.create(static_cast<int>(items.size()), cols, DescriptorType(norm_));
  features.keypoints.reserve(items.size());
  for (std::size_t k = 0; k < items.size(); ++k) {
    features.keypoints.push_back(*items[k].keypoint);
    items[k].descriptors->DecodeRow(items[k].row, features.descriptors.row(static_cast<int>(k)));
  }
  return features;
}

Features FeatureCells::CellFeatures(std::size_t i) const {
  std::vector<Cell> fetched;
  const Cell& cell = Held(i, &fetched);
  Features features;
  features.keypoints = cell.keypoints;
  features.descriptors = cell.descriptors.Decode();
  features.norm = norm_;
  features.extent = WindowExtent(Window(i));
  return features;
}

std::size_t FeatureCells::bytes() const {
  std::size_t bytes = 0;
  for (const Cell& cell : cells_) {
    bytes += cell.keypoints.size() * sizeof(cv::KeyPoint) + cell.descriptors.bytes();
  }
  return bytes;
}

void FeatureCells::Save(BinaryWriter* out) const { SaveRange(out, 0, cells_.size()); }

void FeatureCells::SaveRange(BinaryWriter* out, std::size_t begin, std::size_t end) const {
  GLVL_CHECK(begin <= end && end <= cells_.size());
  out->WriteI32(static_cast<int>(end - begin));
  for (std::size_t i = begin; i < end; ++i) {
    const Cell cell = Fetch(i);  // held, or read from the file
    for (int value : {cell.data.x, cell.data.y, cell.data.width, cell.data.height}) {
      out->WriteI32(value);
    }
    WriteCellFeatures(out, cell);
  }
}

namespace {

// One cell's features as Save() writes them, checked: `where` names the cell in the refusal.
void ReadCellFeatures(BinaryReader* in, DescriptorNorm norm, const cv::Rect& window,
                      const std::string& where, FeatureCells::Cell* cell) {
  const cv::Mat keypoints = in->ReadMat();
  cell->descriptors = CompactDescriptors::Load(in, norm, where);
  GLVL_CHECK_IO((cell->data.empty() || (cell->data & window) == cell->data) &&
                    (keypoints.rows == 0 || (keypoints.cols == 6 && keypoints.type() == CV_32F &&
                                             cv::checkRange(keypoints))) &&
                    cell->descriptors.rows() == keypoints.rows,
                where << " is corrupt (data " << cell->data << ", " << keypoints.rows << " x "
                      << keypoints.cols << " keypoint values, " << cell->descriptors.rows()
                      << " descriptors)");
  cell->keypoints = MatToKeypoints(keypoints);
}

// Cell `data` without its features: what a store holds of a cell whose features are in a file.
FeatureCells::Cell DataOnly(const cv::Rect& data, DescriptorNorm norm) {
  return {data, {}, CompactDescriptors(cv::Mat(), norm)};
}

std::string CellName(FeatureCells::Layout layout, std::size_t i) {
  return GLVL_MESSAGE((layout == FeatureCells::Layout::kGrid ? "feature cell " : "patch ") << i);
}

}  // namespace

void FeatureCells::Set(std::size_t i, Cell cell) {
  GLVL_CHECK(i < cells_.size() && (!source_ || spill_));  // a loaded store is not written
  counts_[i] = cell.keypoints.size();
  const std::size_t bytes =
      cell.keypoints.size() * sizeof(cv::KeyPoint) + cell.descriptors.bytes();
  if (held_bytes_ + bytes <= spill_beyond_) {
    held_bytes_ += bytes;
    cells_[i] = std::move(cell);
    return;
  }
  if (!spill_) {
    // A unique name (mkstemp), written and read through two descriptors, then unlinked: the file
    // is gone with the store, or with the process should it die.
    std::string name =
        (std::filesystem::temp_directory_path() / "glvl_cells_XXXXXX").string();
    const int reserved = ::mkstemp(name.data());
    GLVL_CHECK_IO(reserved >= 0, "cannot create a temporary file for the index build's features "
                                     << "in " << std::filesystem::temp_directory_path()
                                     << " (TMPDIR): " << std::strerror(errno));
    ::close(reserved);
    spill_ = std::make_shared<BinaryWriter>(name);  // writes "<name>.partial", never closed
    source_ = std::make_shared<const PositionalFile>(spill_->partial_path());
    ::unlink(spill_->partial_path().c_str());
    ::unlink(name.c_str());
    spans_.assign(cells_.size(), {0, 0});
  }
  const std::uintmax_t start = spill_->Position();
  WriteCellFeatures(spill_.get(), cell);
  spill_->Flush();
  spans_[i] = {start, spill_->Position() - start};
  cells_[i] = DataOnly(cell.data, norm_);
}

FeatureCells::Cell FeatureCells::Fetch(std::size_t i) const {
  if (!InFile(i)) return cells_[i];
  Cell cell;
  cell.data = cells_[i].data;
  BinaryReader in = source_->Reader(spans_[i].first, spans_[i].second);
  ReadCellFeatures(&in, norm_, Window(i), "'" + source_->path() + "': " + CellName(layout_, i),
                   &cell);
  return cell;
}

void FeatureCells::Load(BinaryReader* in, const std::string& where,
                        const std::string& on_demand_path) {
  LoadRange(in, 0, cells_.size(), where, on_demand_path);
}

void FeatureCells::LoadRange(BinaryReader* in, std::size_t begin, std::size_t end,
                             const std::string& where, const std::string& on_demand_path) {
  GLVL_CHECK(begin <= end && end <= cells_.size());
  GLVL_CHECK(on_demand_path.empty() || (begin == 0 && end == cells_.size()));
  const int count = in->ReadI32();
  GLVL_CHECK_IO(count == static_cast<int>(end - begin),
                where << " has " << count << " feature cells, the map and tiling "
                      << end - begin);
  if (!on_demand_path.empty()) {
    source_ = std::make_shared<const PositionalFile>(on_demand_path);
    spans_.resize(cells_.size());
  }
  int cols = -1;
  std::size_t first = 0;
  for (std::size_t i = begin; i < end; ++i) {
    const std::string cell_where = where + ": " + CellName(layout_, i);
    Cell cell;
    int rect[4];
    for (int& value : rect) value = in->ReadI32();
    cell.data = cv::Rect(rect[0], rect[1], rect[2], rect[3]);
    const std::uintmax_t start = in->Position();
    ReadCellFeatures(in, norm_, Window(i), cell_where, &cell);
    if (cell.descriptors.rows() > 0) {
      GLVL_CHECK_IO(norm_ == DescriptorNorm::kHamming || cell.descriptors.precision() == precision_,
                    cell_where << " has descriptors in "
                               << NameOf(cell.descriptors.precision(), kDescriptorPrecisionNames)
                               << ", the index's options say "
                               << NameOf(precision_, kDescriptorPrecisionNames));
      if (cols < 0) cols = cell.descriptors.cols(), first = i;
      GLVL_CHECK_IO(cell.descriptors.cols() == cols,
                    cell_where << " has descriptors of " << cell.descriptors.cols()
                               << " values, " << CellName(layout_, first) << " of " << cols);
    }
    if (!on_demand_path.empty()) {  // read again from the file when asked for
      counts_[i] = cell.keypoints.size();
      spans_[i] = {start, in->Position() - start};
      cells_[i] = DataOnly(cell.data, norm_);
    } else {
      Set(i, std::move(cell));
    }
  }
}

}  // namespace glvl
