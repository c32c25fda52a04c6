#include "libglvl/retrieval/descriptor_reduction.h"

#include <algorithm>
#include <cmath>

#include "libglvl/util/check.h"

namespace glvl {

DescriptorReduction DescriptorReduction::Fit(const cv::Mat& samples, int dims, bool whiten) {
  GLVL_CHECK_ARG(samples.type() == CV_32F && dims > 0 && samples.rows > dims &&
                     samples.cols > dims,
                 "DescriptorReduction: " << dims << " dimensions cannot be learned from "
                                         << samples.rows << " descriptors of " << samples.cols
                                         << " values (more of both are needed)");
  const cv::PCA pca(samples, cv::noArray(), cv::PCA::DATA_AS_ROW, dims);
  GLVL_CHECK(pca.eigenvectors.rows == dims && pca.eigenvectors.type() == CV_32F);
  DescriptorReduction reduction;
  reduction.mean_ = pca.mean.clone();
  reduction.projection_ = pca.eigenvectors.clone();
  if (whiten) {
    const double floor = std::max(pca.eigenvalues.at<float>(0), 1e-30f) * 1e-6;
    for (int i = 0; i < dims; ++i) {
      reduction.projection_.row(i) /=
          std::sqrt(std::max<double>(pca.eigenvalues.at<float>(i), floor));
    }
  }
  return reduction;
}

cv::Mat DescriptorReduction::Apply(const cv::Mat& rows) const {
  if (empty()) return rows;
  GLVL_CHECK_ARG(rows.type() == CV_32F && rows.cols == input_dims(),
                 "DescriptorReduction: descriptors of " << rows.cols << " values, it reduces "
                                                        << input_dims());
  cv::Mat centred = rows - cv::repeat(mean_, rows.rows, 1);
  cv::Mat reduced = centred * projection_.t();
  for (int r = 0; r < reduced.rows; ++r) {
    // A zero row (VLAD of an image without features) says nothing: it stays zero, scoring 0
    // against everything, rather than becoming the mean's opposite, alike for all such rows.
    const double norm = cv::norm(reduced.row(r));
    if (norm > 0 && cv::countNonZero(rows.row(r)) > 0) {
      reduced.row(r) /= norm;
    } else {
      reduced.row(r).setTo(0);
    }
  }
  return reduced;
}

void DescriptorReduction::Save(BinaryWriter* out) const {
  out->WriteMat(mean_);
  out->WriteMat(projection_);
}

DescriptorReduction DescriptorReduction::Load(BinaryReader* in, const std::string& where) {
  DescriptorReduction reduction;
  reduction.mean_ = in->ReadMat();
  reduction.projection_ = in->ReadMat();
  const cv::Mat& p = reduction.projection_;
  const cv::Mat& m = reduction.mean_;
  const bool none = p.empty() && m.empty();
  GLVL_CHECK_IO(none || (p.type() == CV_32F && m.type() == CV_32F && m.rows == 1 &&
                         m.cols == p.cols && p.rows < p.cols && cv::checkRange(p) &&
                         cv::checkRange(m)),
                where << ": its descriptor reduction is corrupt (a " << p.rows << " x " << p.cols
                      << " projection, a " << m.rows << " x " << m.cols << " mean)");
  return reduction;
}

}  // namespace glvl
