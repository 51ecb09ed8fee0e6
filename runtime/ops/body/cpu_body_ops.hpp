#pragma once
// The cpu backend's body ops (the reference of kernels/body/rot6d_to_matrix.comp,
// forward_kinematics.comp and skin_vertices.comp), on raw host arrays already validated.
// The arithmetic follows the kernels' order, in fp32.
#include "toho/body_ops.hpp"

namespace toho::runtime {

void cpu_rot6d_to_matrix(const Rot6dParams& p, const float* rot6d, float* matrices, int threads);
void cpu_forward_kinematics(const ForwardKinematicsParams& p, const float* rotations, const float* translations,
                            const float* rest_joints, float* joints, float* transforms, float* pose_features,
                            int threads);
void cpu_skin(const SkinParams& p, const float* shaped, const uint32_t* influence_joints,
              const float* influence_weights, const float* pose_offsets, const float* transforms, float* posed,
              int threads);

}  // namespace toho::runtime
