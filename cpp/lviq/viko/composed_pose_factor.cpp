#include "lviq/viko/composed_pose_factor.hpp"

#include <algorithm>
#include <array>
#include <stdexcept>
#include <utility>

namespace lviq {
namespace {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

}  // namespace

Mat6 composeJacobianLeft(const Pose& A, const Pose& B) {
  // R_A Exp(δθ) R_B = R_C Exp(R_Bᵀ δθ); t_A + δt + R_A Exp(δθ) t_B moves by δt − R_A [t_B]× δθ.
  Mat6 J = Mat6::Zero();
  J.topLeftCorner<3, 3>() = Mat3::Identity();
  J.topRightCorner<3, 3>() = -A.R * so3::hat(B.t);
  J.bottomRightCorner<3, 3>() = B.R.transpose();
  return J;
}

Mat6 composeJacobianRight(const Pose& A) {
  Mat6 J = Mat6::Zero();
  J.topLeftCorner<3, 3>() = A.R;
  J.bottomRightCorner<3, 3>() = Mat3::Identity();
  return J;
}

Mat6 inverseJacobian(const Pose& E) {
  // (R Exp(δθ))ᵀ = Rᵀ Exp(−R δθ); −Exp(−δθ) Rᵀ (t + δt) moves by −Rᵀ δt − [Rᵀ t]× δθ.
  Mat6 J = Mat6::Zero();
  J.topLeftCorner<3, 3>() = -E.R.transpose();
  J.topRightCorner<3, 3>() = -so3::hat(E.R.transpose() * E.t);
  J.bottomRightCorner<3, 3>() = -E.R;
  return J;
}

CompositionJacobians compositionJacobians(const Pose& A, const Pose& B, bool invert_b) {
  if (!invert_b) return {composeJacobianLeft(A, B), composeJacobianRight(A)};
  return {composeJacobianLeft(A, B.inverse()), composeJacobianRight(A) * inverseJacobian(B)};
}

ComposedFactor composePoseBlocks(std::shared_ptr<const ceres::CostFunction> inner, const std::vector<FactorBlock>& blocks) {
  if (!inner || inner->parameter_block_sizes().size() != blocks.size()) {
    throw std::invalid_argument("composePoseBlocks: one block per parameter block of the factor");
  }
  ComposedFactor out;
  std::vector<int> sizes;
  auto index = [&](double* block, int size) {
    const auto it = std::find(out.stored.begin(), out.stored.end(), block);
    if (it != out.stored.end()) return static_cast<int>(it - out.stored.begin());
    out.stored.push_back(block);
    sizes.push_back(size);
    return static_cast<int>(out.stored.size()) - 1;
  };
  std::vector<ComposedPoseFactor::Source> sources;
  for (size_t k = 0; k < blocks.size(); ++k) {
    const int size = inner->parameter_block_sizes()[k];
    if (const auto* direct = std::get_if<double*>(&blocks[k])) {
      sources.push_back({index(*direct, size), -1, false});
    } else {
      const ComposedPose& c = std::get<ComposedPose>(blocks[k]);
      if (size != 7) throw std::invalid_argument("composePoseBlocks: a composed block must be a pose (7)");
      sources.push_back({index(c.a, 7), index(c.b, 7), c.invert_b});
    }
  }
  out.cost = std::make_shared<ComposedPoseFactor>(std::move(inner), std::move(sources), std::move(sizes));
  return out;
}

ComposedPoseFactor::ComposedPoseFactor(std::shared_ptr<const ceres::CostFunction> inner, std::vector<Source> sources,
                                       std::vector<int> stored_sizes)
    : inner_(std::move(inner)), sources_(std::move(sources)), tangent_(stored_sizes.size(), false) {
  set_num_residuals(inner_->num_residuals());
  *mutable_parameter_block_sizes() = std::vector<int32_t>(stored_sizes.begin(), stored_sizes.end());
  if (sources_.size() != inner_->parameter_block_sizes().size()) {
    throw std::invalid_argument("ComposedPoseFactor: one source per block of the factor");
  }
  std::vector<int> direct_uses(stored_sizes.size(), 0);
  for (const Source& s : sources_) {
    if (s.b >= 0) tangent_[s.a] = tangent_[s.b] = true;
    else ++direct_uses[s.a];
  }
  for (size_t k = 0; k < stored_sizes.size(); ++k) {
    if (tangent_[k] && stored_sizes[k] != 7) throw std::invalid_argument("ComposedPoseFactor: composed from a non-pose block");
    if (direct_uses[k] > 1) throw std::invalid_argument("ComposedPoseFactor: a stored block given twice directly");
  }
}

bool ComposedPoseFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const size_t n = sources_.size();
  const int rows = num_residuals();
  std::vector<std::array<double, 7>> composed(n);
  std::vector<std::pair<Pose, Pose>> operands(n);  // (A, B) of each composed block
  std::vector<const double*> inner_parameters(n);
  for (size_t k = 0; k < n; ++k) {
    const Source& s = sources_[k];
    if (s.b < 0) {
      inner_parameters[k] = parameters[s.a];
      continue;
    }
    operands[k] = {readPose(parameters[s.a]), readPose(parameters[s.b])};
    const auto& [A, B] = operands[k];
    const Pose C = A * (s.invert_b ? B.inverse() : B);
    storePose(C.t, C.R, composed[k].data());
    inner_parameters[k] = composed[k].data();
  }
  if (jacobians == nullptr) return inner_->Evaluate(inner_parameters.data(), residuals, nullptr);

  const std::vector<int32_t>& inner_sizes = inner_->parameter_block_sizes();
  std::vector<RowMatrix> inner_jacobians(n);
  std::vector<double*> inner_pointers(n);
  for (size_t k = 0; k < n; ++k) {
    inner_jacobians[k].resize(rows, inner_sizes[k]);
    inner_pointers[k] = inner_jacobians[k].data();
  }
  if (!inner_->Evaluate(inner_parameters.data(), residuals, inner_pointers.data())) return false;

  // Stored poses that enter a composition gather their Jacobian on the tangent, then are lifted.
  std::vector<RowMatrix> tangent(tangent_.size());
  for (size_t j = 0; j < tangent_.size(); ++j) {
    if (tangent_[j]) tangent[j] = RowMatrix::Zero(rows, 6);
  }
  const PoseManifold manifold;
  Eigen::Matrix<double, 7, 6, Eigen::RowMajor> plus;
  for (size_t k = 0; k < n; ++k) {
    const Source& s = sources_[k];
    if (s.b < 0 && !tangent_[s.a]) {
      if (jacobians[s.a] != nullptr) {
        Eigen::Map<RowMatrix>(jacobians[s.a], rows, inner_sizes[k]) = inner_jacobians[k];
      }
      continue;
    }
    manifold.PlusJacobian(inner_parameters[k], plus.data());
    const RowMatrix J = inner_jacobians[k] * plus;  // on the inner pose's tangent
    if (s.b < 0) {
      tangent[s.a] += J;
      continue;
    }
    const CompositionJacobians D = compositionJacobians(operands[k].first, operands[k].second, s.invert_b);
    tangent[s.a] += J * D.a;
    tangent[s.b] += J * D.b;
  }
  for (size_t j = 0; j < tangent_.size(); ++j) {
    if (!tangent_[j] || jacobians[j] == nullptr) continue;
    // liftPoseJacobian for a dynamic row count: [J_δp, 4·J_δθ·Eᵀ].
    Eigen::Map<RowMatrix> out(jacobians[j], rows, 7);
    out.leftCols<3>() = tangent[j].leftCols<3>();
    out.rightCols<4>() = 4.0 * tangent[j].rightCols<3>() * quaternionPlusJacobian(PoseBlock(parameters[j]).q).transpose();
  }
  return true;
}

}  // namespace lviq
