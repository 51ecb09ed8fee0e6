// Rotations for the motion output, mirrored by runtime/math/motion_math.hpp.
#ifndef TOHO_ROTATION_GLSL
#define TOHO_ROTATION_GLSL

// 6D "rows" convention (docs/MODEL.md, "Conventions"): r6 = first two rows of R; Gram-Schmidt, then
// the third row is their cross product. Returns R with R[c] the c-th ROW (GLSL mat3 columns
// hold our rows; only the storage order matters here).
mat3 rotation_from_6d(vec3 a1, vec3 a2) {
  const vec3 b1 = normalize(a1);
  const vec3 b2 = normalize(a2 - dot(b1, a2) * b1);
  return mat3(b1, b2, cross(b1, b2));
}

// Shepperd's method on rows r0, r1, r2 of a proper rotation: quaternion (x, y, z, w).
vec4 quaternion_from_rows(mat3 r) {
  const float m00 = r[0].x, m01 = r[0].y, m02 = r[0].z;
  const float m10 = r[1].x, m11 = r[1].y, m12 = r[1].z;
  const float m20 = r[2].x, m21 = r[2].y, m22 = r[2].z;
  const float trace = m00 + m11 + m22;
  vec4 q;
  if (trace > 0.0) {
    const float s = 2.0 * sqrt(trace + 1.0);
    q = vec4((m21 - m12) / s, (m02 - m20) / s, (m10 - m01) / s, 0.25 * s);
  } else if (m00 > m11 && m00 > m22) {
    const float s = 2.0 * sqrt(1.0 + m00 - m11 - m22);
    q = vec4(0.25 * s, (m01 + m10) / s, (m02 + m20) / s, (m21 - m12) / s);
  } else if (m11 > m22) {
    const float s = 2.0 * sqrt(1.0 + m11 - m00 - m22);
    q = vec4((m01 + m10) / s, 0.25 * s, (m12 + m21) / s, (m02 - m20) / s);
  } else {
    const float s = 2.0 * sqrt(1.0 + m22 - m00 - m11);
    q = vec4((m02 + m20) / s, (m12 + m21) / s, 0.25 * s, (m10 - m01) / s);
  }
  return normalize(q);
}

mat3 rows_from_quaternion(vec4 q) {
  const float x = q.x, y = q.y, z = q.z, w = q.w;
  return mat3(vec3(1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - z * w), 2.0 * (x * z + y * w)),
              vec3(2.0 * (x * y + z * w), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - x * w)),
              vec3(2.0 * (x * z - y * w), 2.0 * (y * z + x * w), 1.0 - 2.0 * (x * x + y * y)));
}

// Shortest-path slerp from q0 (s = 0) to q1 (s = 1); nlerp where the two nearly coincide.
vec4 slerp(vec4 q0, vec4 q1, float s) {
  float d = dot(q0, q1);
  if (d < 0.0) {
    q1 = -q1;
    d = -d;
  }
  if (d > 0.9995) return normalize(mix(q0, q1, s));
  const float theta = acos(d);
  return normalize((sin((1.0 - s) * theta) * q0 + sin(s * theta) * q1) / sin(theta));
}

#endif
