#include "libglvl/testing/detector_conformance.h"

#include <cmath>
#include <cstring>
#include <exception>
#include <functional>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <thread>

#include "libglvl/util/check.h"

namespace glvl {

cv::Mat MakeShapesImage(cv::Size size, std::uint64_t seed) {
  cv::RNG rng(seed);
  cv::Mat image(size, CV_8UC1);
  // A gentle gradient, so that no region is exactly flat.
  for (int y = 0; y < size.height; ++y) {
    uchar* row = image.ptr<uchar>(y);
    for (int x = 0; x < size.width; ++x) {
      row[x] = cv::saturate_cast<uchar>(60 + 80.0 * (x + y) / (size.width + size.height));
    }
  }
  const int extent = std::max(4, std::min(size.width, size.height) / 6);
  const int shapes = std::max(1, size.area() / 600);
  for (int i = 0; i < shapes; ++i) {
    const cv::Point centre(rng.uniform(0, size.width), rng.uniform(0, size.height));
    const cv::Scalar colour(rng.uniform(0, 256));
    switch (rng.uniform(0, 3)) {
      case 0: {
        const cv::Size half(rng.uniform(2, extent), rng.uniform(2, extent));
        cv::rectangle(image, centre - cv::Point(half.width, half.height),
                      centre + cv::Point(half.width, half.height), colour, cv::FILLED);
        break;
      }
      case 1:
        cv::circle(image, centre, rng.uniform(2, extent), colour, cv::FILLED, cv::LINE_AA);
        break;
      default: {
        const cv::Point end(rng.uniform(0, size.width), rng.uniform(0, size.height));
        cv::line(image, centre, end, colour, rng.uniform(1, 4), cv::LINE_AA);
        break;
      }
    }
  }
  cv::GaussianBlur(image, image, cv::Size(0, 0), 0.8);
  return image;
}

namespace {

std::string SizeText(const cv::Mat& image) { return GLVL_MESSAGE(image.cols << "x" << image.rows); }

bool SameKeypoint(const cv::KeyPoint& a, const cv::KeyPoint& b) {
  return a.pt == b.pt && a.size == b.size && a.angle == b.angle && a.response == b.response &&
         a.octave == b.octave && a.class_id == b.class_id;
}

bool SameFeatures(const Features& a, const Features& b) {
  if (a.norm != b.norm || a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (!SameKeypoint(a.keypoints[i], b.keypoints[i])) return false;
  }
  const cv::Mat& da = a.descriptors;
  const cv::Mat& db = b.descriptors;
  if (da.rows != db.rows || da.cols != db.cols || da.type() != db.type()) return false;
  for (int row = 0; row < da.rows; ++row) {
    if (std::memcmp(da.ptr(row), db.ptr(row), da.cols * da.elemSize()) != 0) return false;
  }
  return true;
}

class Checker {
 public:
  explicit Checker(const Detector& detector) : detector_(detector), name_(detector.Name()) {}

  std::vector<std::string> Run() {
    const cv::Mat textured = MakeShapesImage(cv::Size(320, 240), 1);
    const cv::Mat portrait = MakeShapesImage(cv::Size(157, 211), 2);

    // Output contract on valid images, and determinism.
    for (const cv::Mat* image : {&textured, &portrait}) {
      const std::string label = "textured " + SizeText(*image) + " image";
      const cv::Mat before = image->clone();
      Features first;
      if (!Detect(*image, {}, label, &first)) continue;
      CheckOutput(first, *image, {}, label);
      if (cv::norm(*image, before, cv::NORM_INF) != 0)
        Fail(label + ": Detect() modified its input");
      if (image == &textured && first.size() < 10) {
        Fail(GLVL_MESSAGE(label << ": found " << first.size()
                                << " keypoints; expected at least 10"));
      }
      Features second;
      if (Detect(*image, {}, label + " (second run)", &second) && !SameFeatures(first, second)) {
        Fail(label + ": not deterministic: two runs on the same image differ");
      }
    }

    CheckMask(textured);
    CheckView(textured);

    // Blank images give nothing; tiny ones give valid output.
    for (const int value : {0, 128, 255}) {
      const cv::Mat blank(240, 320, CV_8UC1, cv::Scalar(value));
      const std::string label = GLVL_MESSAGE("blank 320x240 image of value " << value);
      Features features;
      if (!Detect(blank, {}, label, &features)) continue;
      CheckOutput(features, blank, {}, label);
      if (!features.empty()) {
        Fail(GLVL_MESSAGE(label << ": found " << features.size() << " keypoints; expected none"));
      }
    }
    for (const cv::Size size :
         {cv::Size(1, 1), cv::Size(3, 2), cv::Size(16, 16), cv::Size(40, 7)}) {
      const cv::Mat tiny = MakeShapesImage(size, 3);
      const std::string label = "tiny " + SizeText(tiny) + " image";
      Features features;
      if (Detect(tiny, {}, label, &features)) CheckOutput(features, tiny, {}, label);
    }

    CheckInvalidInput(textured);
    return failures_;
  }

 private:
  void Fail(const std::string& message) { failures_.push_back(name_ + ": " + message); }

  // Runs Detect(); records a failure and returns false when it throws.
  bool Detect(const cv::Mat& image, const cv::Mat& mask, const std::string& label,
              Features* features) {
    try {
      *features = detector_.Detect(image, mask);
      return true;
    } catch (const std::exception& e) {
      Fail(label + ": Detect() threw: " + e.what());
    } catch (...) {
      Fail(label + ": Detect() threw a non-standard exception");
    }
    return false;
  }

  void CheckOutput(const Features& features, const cv::Mat& image, const cv::Mat& mask,
                   const std::string& label) {
    if (features.norm != detector_.Norm()) {
      Fail(GLVL_MESSAGE(label << ": features.norm is " << DescriptorNormName(features.norm)
                              << " but Norm() is " << DescriptorNormName(detector_.Norm())));
    }
    const cv::Mat& descriptors = features.descriptors;
    const int type = DescriptorType(detector_.Norm());
    if (descriptors.rows != static_cast<int>(features.size())) {
      Fail(GLVL_MESSAGE(label << ": " << features.size() << " keypoints but " << descriptors.rows
                              << " descriptor rows"));
    }
    if (!features.empty()) {
      if (descriptors.type() != type) {
        Fail(GLVL_MESSAGE(label << ": descriptors are " << cv::typeToString(descriptors.type())
                                << ", expected " << cv::typeToString(type) << " for the "
                                << DescriptorNormName(detector_.Norm()) << " norm"));
      } else if (descriptors.cols <= 0) {
        Fail(label + ": descriptors have no columns");
      } else {
        if (width_ < 0) width_ = descriptors.cols;
        if (descriptors.cols != width_) {
          Fail(GLVL_MESSAGE(label << ": descriptors are " << descriptors.cols << " wide, but were "
                                  << width_ << " wide on another image"));
        }
        if (type == CV_32F && !cv::checkRange(descriptors)) {
          Fail(label + ": descriptors hold NaN or infinite values");
        }
      }
    }
    const cv::Rect bounds(0, 0, image.cols, image.rows);
    int outside = 0;
    int masked = 0;
    std::string first_outside;
    std::string first_masked;
    for (std::size_t i = 0; i < features.size(); ++i) {
      const cv::KeyPoint& keypoint = features.keypoints[i];
      const cv::Point pixel = KeypointPixel(keypoint);
      const std::string where = GLVL_MESSAGE("keypoint " << i << " at (" << keypoint.pt.x << ", "
                                                         << keypoint.pt.y << ")");
      if (!std::isfinite(keypoint.pt.x) || !std::isfinite(keypoint.pt.y) ||
          !bounds.contains(pixel)) {
        if (outside++ == 0) first_outside = where;
      } else if (!mask.empty() && mask.at<uchar>(pixel) == 0) {
        if (masked++ == 0) first_masked = where;
      }
    }
    if (outside > 0) {
      Fail(GLVL_MESSAGE(label << ": " << outside << " keypoints outside the image, first "
                              << first_outside));
    }
    if (masked > 0) {
      Fail(GLVL_MESSAGE(label << ": " << masked << " keypoints where the mask is 0, first "
                              << first_masked));
    }
  }

  void CheckMask(const cv::Mat& image) {
    // Keeps the image except a vertical band and a disc.
    cv::Mat mask(image.size(), CV_8UC1, cv::Scalar(255));
    mask.colRange(image.cols / 4, image.cols / 2).setTo(0);
    cv::circle(mask, cv::Point(3 * image.cols / 4, image.rows / 2), image.rows / 4, cv::Scalar(0),
               cv::FILLED);
    const std::string label = "textured " + SizeText(image) + " image with a mask";
    Features features;
    if (Detect(image, mask, label, &features)) {
      CheckOutput(features, image, mask, label);
      if (features.empty()) Fail(label + ": found no keypoints where the mask is nonzero");
    }

    const cv::Mat none(image.size(), CV_8UC1, cv::Scalar(0));
    if (Detect(image, none, "all-zero mask", &features) && !features.empty()) {
      Fail(GLVL_MESSAGE("all-zero mask: found " << features.size() << " keypoints; expected none"));
    }

    const cv::Mat all(image.size(), CV_8UC1, cv::Scalar(1));
    Features unmasked;
    if (Detect(image, all, "all-nonzero mask", &features) &&
        Detect(image, {}, "no mask", &unmasked) && !SameFeatures(features, unmasked)) {
      Fail(GLVL_MESSAGE("all-nonzero mask: gives "
                        << features.size() << " features, different from the " << unmasked.size()
                        << " without a mask"));
    }
  }

  void CheckView(const cv::Mat& image) {
    const cv::Rect roi(13, 7, image.cols - 40, image.rows - 30);
    const cv::Mat view = image(roi);
    const std::string label = "a view into a larger image";
    Features from_view;
    Features from_copy;
    if (Detect(view, {}, label, &from_view) && Detect(view.clone(), {}, label, &from_copy)) {
      CheckOutput(from_view, view, {}, label);
      if (!SameFeatures(from_view, from_copy))
        Fail(label + ": differs from the same pixels copied");
    }
  }

  void ExpectInvalid(const std::function<void()>& call, const std::string& label) {
    try {
      call();
      Fail(label + ": did not throw; expected std::invalid_argument");
    } catch (const std::invalid_argument& e) {
      if (std::string(e.what()).empty())
        Fail(label + ": threw std::invalid_argument with no message");
    } catch (const std::exception& e) {
      Fail(label + ": threw " + e.what() + " instead of std::invalid_argument");
    } catch (...) {
      Fail(label + ": threw a non-standard exception instead of std::invalid_argument");
    }
  }

  void CheckInvalidInput(const cv::Mat& image) {
    cv::Mat colour;
    cv::cvtColor(image, colour, cv::COLOR_GRAY2BGR);
    cv::Mat wide;
    image.convertTo(wide, CV_16U, 256);
    cv::Mat real;
    image.convertTo(real, CV_32F, 1.0 / 255);
    const cv::Mat small_mask(image.rows / 2, image.cols, CV_8UC1, cv::Scalar(255));
    const cv::Mat float_mask(image.size(), CV_32FC1, cv::Scalar(1));
    const cv::Mat colour_mask(image.size(), CV_8UC3, cv::Scalar::all(255));
    const Detector& detector = detector_;
    ExpectInvalid([&] { detector.Detect(cv::Mat()); }, "empty image");
    ExpectInvalid([&] { detector.Detect(colour); }, "3-channel image");
    ExpectInvalid([&] { detector.Detect(wide); }, "16-bit image");
    ExpectInvalid([&] { detector.Detect(real); }, "floating-point image");
    ExpectInvalid([&] { detector.Detect(image, small_mask); }, "mask of the wrong size");
    ExpectInvalid([&] { detector.Detect(image, float_mask); }, "floating-point mask");
    ExpectInvalid([&] { detector.Detect(image, colour_mask); }, "3-channel mask");
  }

  const Detector& detector_;
  std::string name_;
  int width_ = -1;  // descriptor width seen first
  std::vector<std::string> failures_;
};

}  // namespace

std::vector<std::string> CheckDetectorConformance(const Detector& detector) {
  return Checker(detector).Run();
}

std::vector<std::string> CheckConcurrentDetection(const Detector& detector, cv::Size size) {
  std::vector<cv::Mat> images;
  for (int i = 0; i < 4; ++i) images.push_back(MakeShapesImage(size, 30 + i));
  std::vector<Features> serial;
  for (const cv::Mat& image : images) serial.push_back(detector.Detect(image));
  std::vector<Features> parallel(images.size());
  std::vector<std::thread> threads;
  for (std::size_t i = 0; i < images.size(); ++i) {
    threads.emplace_back([&, i] { parallel[i] = detector.Detect(images[i]); });
  }
  for (std::thread& thread : threads) thread.join();
  std::vector<std::string> failures;
  for (std::size_t i = 0; i < images.size(); ++i) {
    bool same = parallel[i].size() == serial[i].size() &&
                parallel[i].descriptors.size() == serial[i].descriptors.size();
    for (std::size_t k = 0; same && k < serial[i].size(); ++k) {
      same = parallel[i].keypoints[k].pt == serial[i].keypoints[k].pt;
    }
    same = same && (serial[i].descriptors.empty() ||
                    cv::norm(parallel[i].descriptors, serial[i].descriptors, cv::NORM_INF) == 0);
    if (!same) {
      failures.push_back(GLVL_MESSAGE(detector.Name() << ": image " << i << " gave "
                                                      << parallel[i].size() << " features from a "
                                                      << "thread, " << serial[i].size()
                                                      << " alone, or other values"));
    }
  }
  return failures;
}

}  // namespace glvl
