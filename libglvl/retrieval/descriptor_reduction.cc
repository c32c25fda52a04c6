#include "libglvl/retrieval/descriptor_reduction.h"

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <vector>

#include "libglvl/util/check.h"

// LAPACK's symmetric eigensolver for a range of eigenpairs (MRRR).
extern "C" void ssyevr_(const char* jobz, const char* range, const char* uplo, const int* n,
                        float* a, const int* lda, const float* vl, const float* vu, const int* il,
                        const int* iu, const float* abstol, int* m, float* w, float* z,
                        const int* ldz, int* isuppz, float* work, const int* lwork, int* iwork,
                        const int* liwork, int* info);

namespace glvl {
namespace {

// The `count` largest eigenvalues of symmetric `a` (CV_32F, n x n, overwritten), largest first,
// and their unit eigenvectors as the rows of `vectors`: LAPACK's ssyevr asked for those alone.
void LargestEigenpairs(cv::Mat a, int count, std::vector<float>* values, cv::Mat* vectors) {
  const int n = a.rows, first = n - count + 1, last = n;
  const float unused = 0, abstol = 0;
  int found = 0, info = 0, lwork = -1, liwork = -1, iwork_size = 0;
  float work_size = 0;
  std::vector<float> w(n);
  cv::Mat z(count, n, CV_32F);  // column-major n x count: eigenvector j is row j
  std::vector<int> support(2 * static_cast<std::size_t>(count));
  ssyevr_("V", "I", "U", &n, a.ptr<float>(), &n, &unused, &unused, &first, &last, &abstol, &found,
          w.data(), z.ptr<float>(), &n, support.data(), &work_size, &lwork, &iwork_size, &liwork,
          &info);
  GLVL_CHECK(info == 0);
  lwork = static_cast<int>(work_size);
  liwork = iwork_size;
  std::vector<float> work(lwork);
  std::vector<int> iwork(liwork);
  ssyevr_("V", "I", "U", &n, a.ptr<float>(), &n, &unused, &unused, &first, &last, &abstol, &found,
          w.data(), z.ptr<float>(), &n, support.data(), work.data(), &lwork, iwork.data(), &liwork,
          &info);
  GLVL_CHECK_IO(info == 0 && found == count,
                "DescriptorReduction: LAPACK ssyevr failed (info " << info << ", " << found
                                                                   << " of " << count
                                                                   << " eigenpairs)");
  // Ascending from LAPACK: reversed.
  values->assign(w.rbegin() + (n - count), w.rend());
  cv::flip(z, *vectors, 0);
}

}  // namespace

DescriptorReduction DescriptorReduction::Fit(const cv::Mat& samples, int dims, bool whiten) {
  GLVL_CHECK_ARG(samples.type() == CV_32F && dims > 0 && samples.rows > dims &&
                     samples.cols > dims,
                 "DescriptorReduction: " << dims << " dimensions cannot be learned from "
                                         << samples.rows << " descriptors of " << samples.cols
                                         << " values (more of both are needed)");
  // Principal components as cv::PCA finds them, from the smaller of the two Gram matrices of the
  // centred samples (with fewer samples than values, as a region's 4,096 VLAD descriptors of
  // 8,192 values, the samples' own: its eigenvectors u give the covariance's as X^T u), but
  // solved by LAPACK for the leading `dims` alone: on a region's samples cv::PCA's Jacobi solver
  // took 94 s, this takes 38 s (a third of it the Gram matrix).
  DescriptorReduction reduction;
  cv::reduce(samples, reduction.mean_, 0, cv::REDUCE_AVG);
  const cv::Mat centred = samples - cv::repeat(reduction.mean_, samples.rows, 1);
  const bool by_samples = samples.rows < samples.cols;
  cv::Mat gram;
  cv::mulTransposed(centred, gram, !by_samples);  // rows x rows by samples, else cols x cols
  std::vector<float> variances;
  cv::Mat vectors;
  LargestEigenpairs(gram, dims, &variances, &vectors);
  if (by_samples) {
    vectors = vectors * centred;
    for (int i = 0; i < dims; ++i) {
      const double norm = cv::norm(vectors.row(i));
      if (norm > 0) vectors.row(i) /= norm;
    }
  }
  reduction.projection_ = vectors;
  if (whiten) {
    // Variances (eigenvalues / samples) are relative here: each reduced row is normalised again.
    const double floor = std::max(variances[0], 1e-30f) * 1e-6;
    for (int i = 0; i < dims; ++i) {
      reduction.projection_.row(i) /= std::sqrt(std::max<double>(variances[i], floor));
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
