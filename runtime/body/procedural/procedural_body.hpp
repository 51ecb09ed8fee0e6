#pragma once
// The procedural default body's builder; toho::procedural_body() keeps one built copy.
#include "toho/body.hpp"

namespace toho::body::procedural {

// Builds the body from scratch (every call gives the same bits).
BodyModel build_procedural_body();

}  // namespace toho::body::procedural
