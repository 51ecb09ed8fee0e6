#pragma once
// Small double-precision vectors for building the procedural body. Written out by hand (not
// Eigen) so that every result is the same IEEE sequence of + - * / sqrt on every machine and
// instruction set: the body must come out bit-identical everywhere.
#include <cmath>

namespace toho::body::procedural {

struct Vec2 {
  double x = 0, y = 0;
};

struct Vec3 {
  double x = 0, y = 0, z = 0;

  Vec3& operator+=(const Vec3& o) {
    x += o.x, y += o.y, z += o.z;
    return *this;
  }
  Vec3& operator-=(const Vec3& o) {
    x -= o.x, y -= o.y, z -= o.z;
    return *this;
  }
  Vec3& operator*=(double s) {
    x *= s, y *= s, z *= s;
    return *this;
  }
};

inline Vec3 operator+(Vec3 a, const Vec3& b) { return a += b; }
inline Vec3 operator-(Vec3 a, const Vec3& b) { return a -= b; }
inline Vec3 operator-(const Vec3& a) { return {-a.x, -a.y, -a.z}; }
inline Vec3 operator*(Vec3 a, double s) { return a *= s; }
inline Vec3 operator*(double s, Vec3 a) { return a *= s; }
inline double dot(const Vec3& a, const Vec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline double norm(const Vec3& a) { return std::sqrt(dot(a, a)); }
inline Vec3 normalized(const Vec3& a) { return a * (1.0 / norm(a)); }
inline Vec3 lerp(const Vec3& a, const Vec3& b, double t) { return a + (b - a) * t; }

inline Vec2 operator+(const Vec2& a, const Vec2& b) { return {a.x + b.x, a.y + b.y}; }
inline double norm(const Vec2& a) { return std::sqrt(a.x * a.x + a.y * a.y); }
inline double cross(const Vec2& a, const Vec2& b) { return a.x * b.y - a.y * b.x; }

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kDegree = kPi / 180.0;

// sin and cos from a fixed polynomial after exact-enough range reduction, because libm's may
// differ in the last bit between C libraries. Accurate to about 1e-16 for moderate angles.
inline Vec2 cos_sin(double angle) {
  // angle = q * pi/2 + r with |r| <= pi/4; (cos r, sin r) is then turned by q quarter turns.
  const double quarter = std::nearbyint(angle / (kPi / 2));
  const double r = angle - quarter * (kPi / 2);
  const double r2 = r * r;
  double s = 1.0, c = 1.0;  // Horner form of the Taylor series, to r^19 and r^18
  for (int k = 19; k >= 3; k -= 2) {
    s = 1.0 - r2 * s / ((k - 1) * k);
    c = 1.0 - r2 * c / ((k - 2) * (k - 1));
  }
  s *= r;
  switch (static_cast<long>(quarter) & 3) {
    case 0:
      return {c, s};
    case 1:
      return {-s, c};
    case 2:
      return {-c, -s};
    default:
      return {s, -c};
  }
}

}  // namespace toho::body::procedural
