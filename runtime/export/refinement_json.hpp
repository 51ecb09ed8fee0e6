#pragma once
// Stage 5's per-request figures as JSON ({"name": [before, after], ...}), the same in the .json
// export and toho generate's --json summary.
#include <nlohmann/json.hpp>

#include "toho/generator.hpp"

namespace toho::exports {

nlohmann::json refinement_json(const RefinementFigures& figures);

}  // namespace toho::exports
