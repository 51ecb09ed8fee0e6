#include "runtime/export/refinement_json.hpp"

#include "runtime/math/shortest_number.hpp"

namespace toho::exports {

nlohmann::json refinement_json(const RefinementFigures& f) {
  auto pair = [](const float(&v)[2]) {
    return nlohmann::json::array({runtime::shortest_double(v[0]), runtime::shortest_double(v[1])});
  };
  return {{"planted_intervals", {f.planted_intervals[0], f.planted_intervals[1]}},
          {"foot_slide_cm", pair(f.foot_slide_cm)},
          {"lowest_foot_cm", pair(f.lowest_foot_cm)},
          {"palm_gap_cm", pair(f.palm_gap_cm)},
          {"object_error_cm", pair(f.object_error_cm)},
          {"object_error_degrees", pair(f.object_error_degrees)},
          {"order", "planted_intervals: left, right; the others: before, after"}};
}

}  // namespace toho::exports
