#pragma once
// Stage 3 of TOHO, the motion inbetweener (docs/MODEL.md, "Stage 3"): a hypernetwork turns two
// keyframes into the weights of an implicit neural representation F(τ), synthesized once and
// kept on the backend (a Motion), which is then evaluated at any τ vectors, for many
// sequences at once, in chunks of bounded memory.
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <vector>

#include "toho/backend.hpp"
#include "toho/model.hpp"

namespace toho {

// Two keyframes of one segment, in the segment frame: poses as 6D per joint (6 * joints
// floats, docs/MODEL.md "rows" convention) and SMPL-X translations.
struct SegmentKeyframes {
  std::vector<float> start_pose, end_pose;
  std::array<float, 3> start_translation{}, end_translation{};
};

// Per frame of every sequence, in the order of the τ vectors given: rotations (joints x 3 x 3,
// row-major), translations (3) and, with a contact head, contact logits.
struct MotionFrames {
  std::vector<uint64_t> offsets;  // frames of sequence s are [offsets[s], offsets[s + 1])
  std::vector<float> rotations;
  std::vector<float> translations;
  std::vector<float> contacts;
  uint64_t frames() const { return offsets.empty() ? 0 : offsets.back(); }
};

// Wall time per phase, filled when asked for (each phase then ends with a finish()).
struct InbetweenProfile {
  double hypernetwork_seconds = 0, synthesis_seconds = 0, inr_seconds = 0, output_seconds = 0;
};

class Motion;

class Inbetweener {
 public:
  // Uploads the hypernetwork (its input Norm folded into fc0) and the shared INR weights.
  // The backend must outlive the Inbetweener and every Motion made by it. Sequences are
  // synthesized in groups whose tensors fit one op (Backend::max_op_tensor_bytes);
  // `max_group_sequences` > 0 caps a group further (tests use it).
  Inbetweener(Backend& backend, const Model& model, uint32_t max_group_sequences = 0);
  ~Inbetweener();

  // One hypernetwork pass and FMM synthesis for every segment.
  Motion synthesize(std::span<const SegmentKeyframes> segments, InbetweenProfile* profile = nullptr) const;

  // The same from keyframes already on the backend (the four-stage runtime's path: nothing
  // is read back): x_h is sequences x inbetween_input (raw, docs/MODEL.md, "Stage 3", segment
  // frame), key_rotations sequences x 2 x joints x 9 (start, end; row-major), key_translations
  // sequences x 6. All sequences form one group: at most group_capacity() of them.
  Motion synthesize_on_device(const Tensor& x_h, const Tensor& key_rotations, const Tensor& key_translations,
                              uint32_t sequences) const;
  // How many sequences' synthesized weights fit one op on this backend.
  uint32_t group_capacity() const;

  const ModelManifest& manifest() const;

 private:
  friend class Motion;
  struct Weights;
  struct Group;  // sequences synthesized together: every tensor of a group fits one op
  Group synthesize_group(const Tensor& input, Tensor key_rotations, Tensor key_translations, uint32_t first,
                         uint32_t count, InbetweenProfile* profile) const;
  Backend& backend_;
  uint32_t max_group_sequences_;
  std::shared_ptr<const Weights> weights_;
};

// Receives the frames of one chunk: `first_frame` is the index of its first frame among all
// frames of the call; the spans hold rows x (joints * 9), rows x 3 and rows x contacts floats.
using FrameSink = std::function<void(uint64_t first_frame, uint64_t rows, std::span<const float> rotations,
                                     std::span<const float> translations, std::span<const float> contacts)>;

// One INR layer's synthesized weights, read back for inspection and tests.
struct SynthesizedLayer {
  uint32_t out_features = 0, in_features = 0, w_row_stride = 0;
  std::vector<float> weight;  // sequences x out x w_row_stride (padding zero)
  std::vector<float> bias;    // sequences x out
};

class Motion {
 public:
  size_t sequences() const;
  size_t layers() const;  // INR layers including the output layer
  SynthesizedLayer synthesized_layer(size_t layer) const;
  // Evaluates sequence s at taus[s] (any finite values in [0, 1], any order and length).
  MotionFrames evaluate(std::span<const std::vector<float>> taus, InbetweenProfile* profile = nullptr) const;
  // The same in chunks of at most `chunk_frames` frames, each handed to `sink` as it is done:
  // device and host memory stay bounded by the chunk, whatever the total.
  void evaluate(std::span<const std::vector<float>> taus, uint32_t chunk_frames, const FrameSink& sink,
                InbetweenProfile* profile = nullptr) const;

  // Records the evaluation of `pieces` (rows of `tau`, sequences of this motion) into device
  // tensors, rows x joints x 9, rows x 3 and rows x contacts; nothing is read back. For a motion
  // of one group (synthesize_on_device), as the four-stage runtime makes them.
  void record(std::span<const FramePiece> pieces, const Tensor& tau, uint32_t rows, Tensor& rotations,
              Tensor& translations, Tensor* contacts) const;

  static constexpr uint32_t kDefaultChunkFrames = 16384;

 private:
  friend class Inbetweener;
  struct State;
  void record_chunk(const Inbetweener::Group& group, std::span<const FramePiece> pieces, uint32_t rows,
                    const Tensor& tau, Tensor& act_a, Tensor& act_b, Tensor& y, Tensor& rotations, Tensor& translations,
                    Tensor* contact_logits, InbetweenProfile* profile) const;
  explicit Motion(std::shared_ptr<const State> state);
  std::shared_ptr<const State> state_;
};

}  // namespace toho
