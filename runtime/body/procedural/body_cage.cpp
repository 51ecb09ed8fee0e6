#include "runtime/body/procedural/body_cage.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <utility>
#include <vector>

#include "runtime/body/procedural/cage_tube.hpp"

namespace toho::body::procedural {
namespace {

constexpr uint32_t kTorsoColumns = 12;  // column 0 faces +z, column 3 is the left side (+x)
constexpr uint32_t kTorsoRings = 7;     // crotch level up to the shoulder tops

SkinWeights only(uint32_t j) { return {{j, 1.0}}; }
SkinWeights half(uint32_t a, uint32_t b) { return {{a, 0.5}, {b, 0.5}}; }

const Vec3 kX{1, 0, 0}, kY{0, 1, 0}, kZ{0, 0, 1};

class CageBuilder {
 public:
  explicit CageBuilder(const BodyParams& params) : p_(params), s_(make_skeleton(params)) {
    // Girth changes flesh, and the torso more than the limbs, the head least.
    const double g = params.girth - 1.0;
    torso_girth_ = 1.0 + g;
    limb_girth_ = 1.0 + 0.7 * g;
    neck_girth_ = 1.0 + 0.6 * g;
    head_girth_ = 1.0 + 0.15 * g;
    hand_girth_ = 1.0 + 0.3 * g;
  }

  BodyCage build() {
    torso();
    neck_and_head();
    for (uint32_t side = 0; side < 2; ++side) {
      arm(side);
      leg(side);
    }
    m_.compact();
    m_.check_closed_manifold();
    for (Vec3& p : m_.positions) p = apply_stature(p, p_.stature);
    for (Vec3& j : s_.joints) j = apply_stature(j, p_.stature);
    for (auto& hand : s_.fingertips)
      for (Vec3& tip : hand) tip = apply_stature(tip, p_.stature);
    s_.floor_y = apply_stature({0, s_.floor_y, 0}, p_.stature).y;
    return {std::move(m_), s_};
  }

 private:
  const Vec3& joint_at(uint32_t id) const { return s_.joints[id]; }

  // --- torso: rings of 12 around the spine, from the crotch to the shoulder tops ---------------
  struct TorsoRing {
    double y, half_width, front, back, z_center, box, side_lift;
  };

  SkinWeights torso_weights(uint32_t ring, const Vec2& d) const {
    const SideJoints side = side_joints(d.x > 0 ? 0 : 1);
    const double lateral = std::fabs(d.x);
    switch (ring) {
      case 0:
      case 1:
        return only(joint::pelvis);
      case 2:
        return half(joint::pelvis, joint::spine1);
      case 3:
        return only(joint::spine1);
      case 4:
        return half(joint::spine1, joint::spine2);
      case 5:  // the armpits follow the collar a little when the arm rises
        if (lateral > 0.8) return {{joint::spine3, 0.7}, {side.collar, 0.3}};
        return half(joint::spine2, joint::spine3);
      default:
        if (lateral > 0.8) return {{joint::spine3, 0.4}, {side.collar, 0.6}};
        if (lateral > 0.4) return {{joint::spine3, 0.7}, {side.collar, 0.3}};
        return only(joint::spine3);
    }
  }

  void torso() {
    const double g = torso_girth_, ts = s_.torso_length;
    const double hw = p_.hip_width, sw = p_.shoulder_width, belly = p_.belly, chest = p_.chest;
    const std::array<TorsoRing, kTorsoRings> rings = {{
        {-0.105, 0.170 * hw * g, 0.085 * g, 0.125 * g, -0.015, 1.10, 0.0},  // crotch, buttocks
        {-0.030, 0.176 * hw * g, 0.098 * g, 0.138 * g, -0.015, 1.12, 0.0},  // hips
        {0.060 * ts, 0.158 * (1 + 0.5 * (hw - 1)) * g, (0.108 + 0.6 * belly) * g, 0.102 * g, 0.0, 1.05, 0.0},
        {0.145 * ts, (0.130 + 0.3 * belly) * g, (0.104 + belly) * g, 0.088 * g, 0.005, 1.0, 0.0},  // waist
        {0.240 * ts, 0.150 * g, (0.114 + 0.4 * belly + 0.3 * chest) * g, 0.098 * g, 0.0, 1.0, 0.0},
        {0.330 * ts, (0.168 + 0.5 * chest) * (1 + 0.5 * (sw - 1)) * g, (0.135 + chest) * g, (0.105 + 0.3 * chest) * g,
         0.0, 1.05, 0.015},                                                       // chest, armpits
        {0.440 * ts, 0.182 * sw * g, 0.085 * g, 0.092 * g, -0.020, 1.20, 0.014},  // shoulder tops
    }};
    for (uint32_t k = 0; k < kTorsoRings; ++k) {
      const TorsoRing& r = rings[k];
      const Section section{r.half_width, r.half_width, r.front, r.back, r.box};
      for (uint32_t j = 0; j < kTorsoColumns; ++j) {
        const Vec2 cs = cos_sin(2 * kPi * j / kTorsoColumns);
        const Vec2 d{cs.y, cs.x};  // (x, z): column 0 at the front, turning toward +x
        const Vec2 p = section_point(section, d);
        ring_[k][j] = m_.add_vertex({p.x, r.y + r.side_lift * std::fabs(d.x), r.z_center + p.y}, torso_weights(k, d));
      }
    }
    for (uint32_t k = 0; k + 1 < kTorsoRings; ++k) {
      for (uint32_t j = 0; j < kTorsoColumns; ++j) {
        const uint32_t n = (j + 1) % kTorsoColumns;
        band_[k][j] = m_.add_face({ring_[k][j], ring_[k][n], ring_[k + 1][n], ring_[k + 1][j]});
      }
    }
    // The bottom is two faces, one per leg, meeting at the crotch point.
    const uint32_t crotch = m_.add_vertex({0, -0.165, -0.005}, only(joint::pelvis));
    const auto& bottom = ring_[0];
    leg_face_[0] = m_.add_face({bottom[6], bottom[5], bottom[4], bottom[3], bottom[2], bottom[1], bottom[0], crotch});
    leg_face_[1] = m_.add_face({bottom[0], bottom[11], bottom[10], bottom[9], bottom[8], bottom[7], bottom[6], crotch});
    std::vector<uint32_t> top(ring_[kTorsoRings - 1].begin(), ring_[kTorsoRings - 1].end());
    top_face_ = m_.add_face(top);
    // Each arm grows from two side faces of the top band merged into a hexagon.
    const uint32_t top_band = kTorsoRings - 2;
    arm_face_[0] = m_.merge(std::array{band_[top_band][2], band_[top_band][3]});
    arm_face_[1] = m_.merge(std::array{band_[top_band][8], band_[top_band][9]});
  }

  // --- neck and head: the top face extruded into rings of 12 -----------------------------------
  void neck_and_head() {
    const Vec3 neck = joint_at(joint::neck), head = joint_at(joint::head);
    const double hs = p_.head_size, gn = neck_girth_, gh = head_girth_ * hs;
    Tube tube(m_, top_face_, make_frame(kY, kX, kZ));
    // A ring tilted forward-down by `tilt` (the front lower than the back).
    auto frame = [](double tilt) { return make_frame({0, 1, tilt}, kX, kZ); };
    tube.extrude(m_, neck + Vec3{0, 0.008, 0.005}, frame(0.30),
                 Section{0.057 * gn, 0.057 * gn, 0.053 * gn, 0.058 * gn, 1.0}, half(joint::spine3, joint::neck));
    tube.extrude(m_, neck + Vec3{0, 0.045, 0.012}, frame(0.35),
                 Section{0.054 * gn, 0.054 * gn, 0.050 * gn, 0.055 * gn, 1.0}, only(joint::neck));
    // The lower face moves with the jaw toward the front; the jaw line's back half follows the
    // neck as much as the head.
    auto lower_face = [](double jaw_share, double neck_share) {
      return [=](const Vec2& d) {
        const double front = std::max(0.0, d.y);
        const double jaw = jaw_share * front, neck_part = neck_share * (1 - front);
        SkinWeights w{{joint::head, 1.0 - jaw - neck_part}};
        if (jaw > 0) w.push_back({joint::jaw, jaw});
        if (neck_part > 0) w.push_back({joint::neck, neck_part});
        return w;
      };
    };
    auto head_ring = [&](const Vec3& offset, double tilt, Section section,
                         const std::function<SkinWeights(const Vec2&)>& w) {
      return tube.extrude(m_, head + offset * hs, frame(tilt), scaled(section, gh), w);
    };
    const auto chin = head_ring({0, -0.015, 0.008}, 0.40, {0.056, 0.056, 0.074, 0.072, 1.0}, lower_face(0.7, 0.5));
    const auto nose = head_ring({0, 0.035, 0.002}, 0.05, {0.070, 0.070, 0.088, 0.096, 1.0}, lower_face(0.25, 0.0));
    const auto head_only = [](const Vec2&) { return only(joint::head); };
    const auto eyes = head_ring({0, 0.078, -0.005}, 0.0, {0.079, 0.079, 0.097, 0.106, 1.0}, head_only);
    head_ring({0, 0.128, -0.010}, 0.0, {0.078, 0.078, 0.096, 0.102, 1.0}, head_only);
    head_ring({0, 0.180, -0.012}, 0.0, {0.060, 0.060, 0.065, 0.074, 1.0}, head_only);
    // Face relief on the front column: the nose, the chin, and the eye sockets beside the nose.
    const size_t front = tube.corner_toward({0, 1});
    m_.positions[chin[front]] += Vec3{0, -0.008 * hs, 0.010 * hs};
    const size_t n = eyes.size(), right = (front + n - 1) % n, left = (front + 1) % n;
    for (size_t beside : {left, right}) m_.positions[eyes[beside]] += Vec3{0, 0, -0.008 * hs};
    // The nose: the two faces beside the front column between the nose and eye rings, merged and
    // pulled out as a narrower copy of themselves.
    std::vector<uint32_t> bridge;
    for (size_t side : {right, left}) {
      const std::array<uint32_t, 4> corners = {nose[front], nose[side], eyes[front], eyes[side]};
      bridge.push_back(m_.face_with_vertices(corners));
    }
    extrude_scaled(m_, m_.merge(bridge), 0.45, Vec3{0, -0.008, 0.024} * hs, only(joint::head));
  }

  // --- arms, hands, fingers ---------------------------------------------------------------------
  Frame limb_frame(const Vec3& axis) const { return make_frame(axis, kZ, kY); }

  void arm(uint32_t side) {
    const SideJoints id = side_joints(side);
    const double sx = side_sign(side), gl = limb_girth_;
    const Vec3 shoulder = joint_at(id.shoulder), elbow = joint_at(id.elbow), wrist = joint_at(id.wrist);
    const Frame upper = limb_frame(elbow - shoulder), fore = limb_frame(wrist - elbow);
    Tube tube(m_, arm_face_[side], limb_frame({sx, 0, 0}));
    // Sections: (front, back, up, down).
    tube.extrude(m_, shoulder + Vec3{sx * 0.035, 0.002, 0.0}, upper, scaled({0.058, 0.058, 0.062, 0.052}, gl),
                 {{id.collar, 0.35}, {id.shoulder, 0.65}});
    tube.extrude(m_, lerp(shoulder, elbow, 0.40), upper, scaled({0.054, 0.054, 0.052, 0.052}, gl), only(id.shoulder));
    tube.extrude(m_, elbow, lerp_frame(upper, fore), scaled({0.044, 0.046, 0.042, 0.041}, gl),
                 half(id.shoulder, id.elbow));
    tube.extrude(m_, lerp(elbow, wrist, 0.22), fore, scaled({0.050, 0.050, 0.045, 0.044}, gl), only(id.elbow));
    tube.extrude(m_, lerp(elbow, wrist, 0.60), fore, scaled({0.040, 0.040, 0.033, 0.032}, gl), only(id.elbow));
    tube.extrude(m_, wrist - fore.axis * 0.004, fore, scaled({0.031, 0.031, 0.022, 0.021, 1.3}, gl),
                 half(id.elbow, id.wrist));
    hand(side, tube, fore);
  }

  static Frame lerp_frame(const Frame& a, const Frame& b) { return make_frame(a.axis + b.axis, a.u + b.u, a.v + b.v); }

  void hand(uint32_t side, Tube& tube, const Frame& frame) {
    const SideJoints id = side_joints(side);
    const Vec3 wrist = joint_at(id.wrist);
    const double hf = p_.hand_foot_size, size = hf * hand_girth_;
    // The palm: a flat box (box = 2 puts the hexagon's corners on a rectangle).
    auto palm = [&](double along, Section s, const SkinWeights& w) {
      s.box = 2.0;
      return tube.extrude(m_, wrist + frame.axis * (along * hf), frame, scaled(s, size), w);
    };
    const auto p1 = palm(0.022, {0.041, 0.037, 0.019, 0.018}, only(id.wrist));
    const auto p2 = palm(0.045, {0.048, 0.046, 0.018, 0.017}, only(id.wrist));
    palm(0.066, {0.047, 0.046, 0.016, 0.016}, only(id.wrist));
    constexpr double kHalfWidth = 0.046;
    const auto knuckles = palm(0.082, {kHalfWidth, kHalfWidth, 0.014, 0.013}, only(id.wrist));

    // Knuckle corners: top and bottom rows, each from the thumb side (+u) to the pinky side.
    std::array<uint32_t, 3> top{}, bottom{};
    for (uint32_t row = 0; row < 2; ++row) {
      const double up = row == 0 ? 1.0 : -1.0;
      auto& out = row == 0 ? top : bottom;
      out = {knuckles[tube.corner_toward({1, up})], knuckles[tube.corner_toward({0, up})],
             knuckles[tube.corner_toward({-1, up})]};
    }
    const auto& fb = id.finger_base;
    // The knuckle line follows the finger bases (the pinky's sits further back), and each corner
    // is shared half by the wrist, half by the fingers beside it.
    const std::array<SkinWeights, 3> corner_weights = {
        SkinWeights{{id.wrist, 0.5}, {fb[index_finger], 0.5}},
        SkinWeights{{id.wrist, 0.5}, {fb[middle_finger], 0.25}, {fb[ring_finger], 0.25}},
        SkinWeights{{id.wrist, 0.5}, {fb[pinky], 0.5}},
    };
    const std::array<double, 3> corner_setback = {0.002, -0.002, 0.006};
    for (uint32_t c = 0; c < 3; ++c) {
      for (uint32_t v : {top[c], bottom[c]}) {
        m_.positions[v] -= frame.axis * (corner_setback[c] * hf);
        m_.weights[v] = corner_weights[c];
      }
    }
    // Split the distal face into four finger bases: a vertex in each half of both rows...
    auto split = [&](uint32_t a, uint32_t b, const SkinWeights& w) {
      return m_.split_edge(a, b, lerp(m_.positions[a], m_.positions[b], 0.5), w);
    };
    const SkinWeights index_middle{{id.wrist, 0.5}, {fb[index_finger], 0.25}, {fb[middle_finger], 0.25}};
    const SkinWeights ring_pinky{{id.wrist, 0.5}, {fb[ring_finger], 0.25}, {fb[pinky], 0.25}};
    const std::array<uint32_t, 5> top_row = {top[0], split(top[0], top[1], index_middle), top[1],
                                             split(top[1], top[2], ring_pinky), top[2]};
    const std::array<uint32_t, 5> bottom_row = {bottom[0], split(bottom[0], bottom[1], index_middle), bottom[1],
                                                split(bottom[1], bottom[2], ring_pinky), bottom[2]};
    // ...then three chords across it.
    for (uint32_t c = 1; c < 4; ++c) {
      const std::array<uint32_t, 2> chord = {top_row[c], bottom_row[c]};
      m_.split_face(m_.face_with_vertices(chord), top_row[c], bottom_row[c]);
    }
    for (uint32_t f = 0; f < 4; ++f) {
      const std::array<uint32_t, 4> corners = {top_row[f], top_row[f + 1], bottom_row[f + 1], bottom_row[f]};
      finger(side, static_cast<Finger>(f + 1), m_.face_with_vertices(corners));
    }
    // The thumb grows from the palm's thumb-side face between the first two palm rings.
    const size_t up = tube.corner_toward({1, 0.5}), down = tube.corner_toward({1, -0.5});
    const std::array<uint32_t, 4> thumb_corners = {p1[up], p1[down], p2[up], p2[down]};
    thumb_from(side, m_.face_with_vertices(thumb_corners));
  }

  void finger(uint32_t side, Finger f, uint32_t base_face) {
    const SideJoints id = side_joints(side);
    const uint32_t j1 = id.finger_base[f];
    const Vec3 a = joint_at(j1), b = joint_at(j1 + 1), c = joint_at(j1 + 2), tip = s_.fingertips[side][f];
    const Frame frame = limb_frame(b - a);
    Tube tube(m_, base_face, frame);
    static constexpr double kThickness[kFingers] = {1.0, 1.0, 1.04, 0.98, 0.92};
    const double k = kThickness[f] * p_.hand_foot_size * hand_girth_;
    auto ring = [&](const Vec3& center, double across, double up, const SkinWeights& w) {
      tube.extrude(m_, center, frame, scaled({across, across, up, up, 2.0}, k), w);
    };
    ring(lerp(a, b, 0.45), 0.0094, 0.0102, only(j1));
    ring(b, 0.0095, 0.0108, half(j1, j1 + 1));
    ring(c, 0.0086, 0.0098, half(j1 + 1, j1 + 2));
    ring(lerp(c, tip, 0.8), 0.0080, 0.0080, only(j1 + 2));
  }

  void thumb_from(uint32_t side, uint32_t base_face) {
    const SideJoints id = side_joints(side);
    const double sx = side_sign(side);
    const uint32_t t1 = id.finger_base[thumb];
    const Vec3 a = joint_at(t1), b = joint_at(t1 + 1), c = joint_at(t1 + 2), tip = s_.fingertips[side][thumb];
    const Frame first = make_frame(b - a, {sx, 0, 0}, kY), second = make_frame(tip - c, {sx, 0, 0}, kY);
    Tube tube(m_, base_face, first);
    const double k = p_.hand_foot_size * hand_girth_;
    auto ring = [&](const Vec3& center, const Frame& frame, double across, double up, const SkinWeights& w) {
      tube.extrude(m_, center, frame, scaled({across, across, up, up, 2.0}, k), w);
    };
    ring(a + first.axis * 0.022, first, 0.0145, 0.0130, half(id.wrist, t1));
    ring(b, lerp_frame(first, second), 0.0115, 0.0110, half(t1, t1 + 1));
    ring(c, second, 0.0108, 0.0100, half(t1 + 1, t1 + 2));
    ring(lerp(c, tip, 0.8), second, 0.0095, 0.0085, only(t1 + 2));
  }

  // --- legs and feet ----------------------------------------------------------------------------
  void leg(uint32_t side) {
    const SideJoints id = side_joints(side);
    const double sx = side_sign(side), gl = limb_girth_;
    const Vec3 hip = joint_at(id.hip), knee = joint_at(id.knee), ankle = joint_at(id.ankle);
    // u points away from the body's midline on both sides, v forward.
    auto frame = [&](const Vec3& axis) { return make_frame(axis, {sx, 0, 0}, kZ); };
    const Frame thigh = frame(knee - hip), shank = frame(ankle - knee), down = frame({0, -1, 0});
    Tube tube(m_, leg_face_[side], down);
    // Sections: (outer, inner, front, back).
    tube.extrude(m_, hip + Vec3{sx * 0.004, -0.10, 0.005}, thigh, scaled({0.098, 0.085, 0.092, 0.100}, gl),
                 half(joint::pelvis, id.hip));
    tube.extrude(m_, lerp(hip, knee, 0.50), thigh, scaled({0.080, 0.074, 0.080, 0.077}, gl), only(id.hip));
    tube.extrude(m_, knee + Vec3{0, 0, 0.004}, lerp_frame(thigh, shank), scaled({0.056, 0.056, 0.062, 0.052}, gl),
                 half(id.hip, id.knee));
    tube.extrude(m_, lerp(knee, ankle, 0.30), shank, scaled({0.060, 0.058, 0.052, 0.078}, gl), only(id.knee));
    const auto ankle_ring =
        tube.extrude(m_, ankle, shank, scaled({0.036, 0.036, 0.038, 0.038}, gl), half(id.knee, id.ankle));
    const auto mid_ring = tube.extrude(m_, ankle + Vec3{0, -0.035, -0.012}, down,
                                       scaled({0.040, 0.040, 0.044, 0.054}, gl), only(id.ankle));
    const auto sole_ring = tube.extrude(m_, ankle + Vec3{0, -0.066, -0.018}, down,
                                        scaled({0.038, 0.037, 0.050, 0.062, 1.2}, gl), only(id.ankle));
    // The foot: the four front faces of the last two bands merged into one, then extruded forward.
    const size_t n = tube.directions().size(), front = tube.corner_toward({0, 1});
    const size_t before = (front + n - 1) % n, after = (front + 1) % n;
    const std::array<std::pair<const std::vector<uint32_t>*, const std::vector<uint32_t>*>, 2> bands = {
        {{&ankle_ring, &mid_ring}, {&mid_ring, &sole_ring}}};
    std::vector<uint32_t> block;
    for (const auto& [upper, lower] : bands) {
      for (const auto& [a, b] : {std::pair{before, front}, std::pair{front, after}}) {
        const std::array<uint32_t, 4> corners = {(*upper)[a], (*upper)[b], (*lower)[a], (*lower)[b]};
        block.push_back(m_.face_with_vertices(corners));
      }
    }
    foot(side, m_.merge(block));
  }

  void foot(uint32_t side, uint32_t face) {
    const SideJoints id = side_joints(side);
    const double sx = side_sign(side), hf = p_.hand_foot_size, gl = limb_girth_;
    const Vec3 ankle = joint_at(id.ankle), ball = joint_at(id.foot);
    const Vec3 forward = normalized({ball.x - ankle.x, 0, ball.z - ankle.z});
    const Frame frame = make_frame(forward, {sx, 0, 0}, kY);
    Tube tube(m_, face, frame);
    const double floor = s_.floor_y;
    // Rings stand on the floor: center height = half the ring's height. Sections (outer, inner,
    // up, down), the width scaling with the foot size, the height with girth.
    auto ring = [&](const Vec3& at, double outer, double inner, double height, double box, const SkinWeights& w) {
      const double half_height = 0.5 * height * gl;
      const Vec3 center{at.x, floor + half_height, at.z};
      tube.extrude(m_, center, frame, {outer * hf * gl, inner * hf * gl, half_height, half_height, box}, w);
    };
    ring(ankle + forward * (0.070 * hf), 0.042, 0.044, 0.066, 2.0, only(id.ankle));
    ring(ball, 0.046, 0.050, 0.042, 2.0, half(id.ankle, id.foot));
    ring(ball + forward * (0.038 * hf), 0.038, 0.046, 0.030, 1.6, only(id.foot));
  }

  BodyParams p_;
  Skeleton s_;
  PolygonMesh m_;
  double torso_girth_ = 1, limb_girth_ = 1, neck_girth_ = 1, head_girth_ = 1, hand_girth_ = 1;
  std::array<std::array<uint32_t, kTorsoColumns>, kTorsoRings> ring_{};
  std::array<std::array<uint32_t, kTorsoColumns>, kTorsoRings - 1> band_{};
  uint32_t top_face_ = 0;
  std::array<uint32_t, 2> leg_face_{}, arm_face_{};
};

}  // namespace

BodyCage build_body_cage(const BodyParams& params) { return CageBuilder(params).build(); }

}  // namespace toho::body::procedural
