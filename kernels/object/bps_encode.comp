#version 450
// The BPS feature of the goal net (docs/MODEL.md, "Stage 2"): for each (basis point k, request r),
// min_j |R_r p_j - b_k| over the request's object points. One invocation per basis point;
// the points are streamed once per invocation, rotated on the fly (the rotation is uniform
// per workgroup row, so it is loaded once).
// Mirrored by cpu_bps_encode in runtime/ops/object/cpu_object_ops.cpp.
layout(local_size_x = 64) in;

layout(std430, binding = 0) readonly buffer Points { float points[]; };        // [R][P][3]
layout(std430, binding = 1) readonly buffer Rotations { float rotations[]; };  // [R][9]
layout(std430, binding = 2) readonly buffer Basis { float basis[]; };          // [K][3]
layout(std430, binding = 3) writeonly buffer Out { float out_data[]; };        // [R][row stride]

// Mirrored by BpsPushConstants in runtime/ops/object/object_plan.hpp.
layout(push_constant) uniform BpsPush {
  uint points;
  uint basis_points;
  uint out_row_stride;
  uint out_column;
  uint request_base;
} pc;

void main() {
  const uint k = gl_GlobalInvocationID.x;
  const uint request = gl_WorkGroupID.y + pc.request_base;
  if (k >= pc.basis_points) return;
  const uint ro = request * 9u;
  const vec3 r0 = vec3(rotations[ro], rotations[ro + 1u], rotations[ro + 2u]);
  const vec3 r1 = vec3(rotations[ro + 3u], rotations[ro + 4u], rotations[ro + 5u]);
  const vec3 r2 = vec3(rotations[ro + 6u], rotations[ro + 7u], rotations[ro + 8u]);
  const vec3 b = vec3(basis[3u * k], basis[3u * k + 1u], basis[3u * k + 2u]);
  float best = 3.402823e38;
  const uint po = request * pc.points * 3u;
  for (uint j = 0u; j < pc.points; ++j) {
    const vec3 p = vec3(points[po + 3u * j], points[po + 3u * j + 1u], points[po + 3u * j + 2u]);
    const vec3 d = vec3(dot(r0, p), dot(r1, p), dot(r2, p)) - b;
    best = min(best, dot(d, d));
  }
  out_data[request * pc.out_row_stride + pc.out_column + k] = sqrt(best);
}
