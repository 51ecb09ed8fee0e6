// Best-fit rotation between two small point sets, mirrored by runtime/math/kabsch.hpp.
#ifndef TOHO_KABSCH_GLSL
#define TOHO_KABSCH_GLSL

// One Jacobi rotation of the symmetric 4x4 A on the (p, q) plane, accumulated into V.
// Called with constant p, q only, so every index is static after inlining.
void jacobi_rotate(inout mat4 a, inout mat4 v, const int p, const int q) {
  const float apq = a[p][q];
  if (abs(apq) < 1e-30) return;
  const float theta = (a[q][q] - a[p][p]) / (2.0 * apq);
  const float t = sign(theta) / (abs(theta) + sqrt(theta * theta + 1.0)) + (theta == 0.0 ? 1.0 : 0.0);
  const float c = inversesqrt(t * t + 1.0);
  const float s = t * c;
  // A <- J^T A J with J the rotation in the (p, q) plane: columns then rows.
  for (int k = 0; k < 4; ++k) {
    const float akp = a[k][p], akq = a[k][q];
    a[k][p] = c * akp - s * akq;
    a[k][q] = s * akp + c * akq;
  }
  for (int k = 0; k < 4; ++k) {
    const float apk = a[p][k], aqk = a[q][k];
    a[p][k] = c * apk - s * aqk;
    a[q][k] = s * apk + c * aqk;
  }
  for (int k = 0; k < 4; ++k) {
    const float vkp = v[k][p], vkq = v[k][q];
    v[k][p] = c * vkp - s * vkq;
    v[k][q] = s * vkp + c * vkq;
  }
}

// Horn (1987): the unit quaternion (w, x, y, z) of the rotation R minimizing Σ |a_i - R b_i|^2
// is the eigenvector of the largest eigenvalue of N(S), S = Σ b_i a_i^T. Eight fixed sweeps
// (4x4 Jacobi converges quadratically); ties keep the lower index, so S = 0 gives the identity.
// Returns R as rows.
mat3 best_rotation(mat3 s) {
  // s[r][c] = S_rc (GLSL: s[r] is our row r, as everywhere in these kernels).
  const float sxx = s[0][0], sxy = s[0][1], sxz = s[0][2];
  const float syx = s[1][0], syy = s[1][1], syz = s[1][2];
  const float szx = s[2][0], szy = s[2][1], szz = s[2][2];
  mat4 a = mat4(vec4(sxx + syy + szz, syz - szy, szx - sxz, sxy - syx),
                vec4(syz - szy, sxx - syy - szz, sxy + syx, szx + sxz),
                vec4(szx - sxz, sxy + syx, -sxx + syy - szz, syz + szy),
                vec4(sxy - syx, szx + sxz, syz + szy, -sxx - syy + szz));
  mat4 v = mat4(1.0);
  for (int sweep = 0; sweep < 8; ++sweep) {
    jacobi_rotate(a, v, 0, 1);
    jacobi_rotate(a, v, 0, 2);
    jacobi_rotate(a, v, 0, 3);
    jacobi_rotate(a, v, 1, 2);
    jacobi_rotate(a, v, 1, 3);
    jacobi_rotate(a, v, 2, 3);
  }
  // Eigenvector k is column k of V: v[i][k] with our (row, column) indexing.
  int best = 0;
  float best_value = a[0][0];
  if (a[1][1] > best_value) { best = 1; best_value = a[1][1]; }
  if (a[2][2] > best_value) { best = 2; best_value = a[2][2]; }
  if (a[3][3] > best_value) { best = 3; }
  vec4 q = best == 0 ? vec4(v[0][0], v[1][0], v[2][0], v[3][0])
         : best == 1 ? vec4(v[0][1], v[1][1], v[2][1], v[3][1])
         : best == 2 ? vec4(v[0][2], v[1][2], v[2][2], v[3][2])
                     : vec4(v[0][3], v[1][3], v[2][3], v[3][3]);
  q = normalize(q);
  const float w = q.x, x = q.y, y = q.z, z = q.w;
  return mat3(vec3(1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - z * w), 2.0 * (x * z + y * w)),
              vec3(2.0 * (x * y + z * w), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - x * w)),
              vec3(2.0 * (x * z - y * w), 2.0 * (y * z + x * w), 1.0 - 2.0 * (x * x + y * y)));
}

#endif
