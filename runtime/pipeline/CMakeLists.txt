# The stages and what runs them: the cVAE decoders (stages 1-2), the inbetweener (stage 3),
# τ schedules, the request checks and envelope, the Generator (stages 1-5 on a Backend) and the self-test.
toho_layer(toho_pipeline DEPENDS nlohmann_json::nlohmann_json Eigen3::Eigen glm::glm OpenMP::OpenMP_CXX SOURCES
  cvae_decoder.cpp
  inbetweener.cpp
  tau_schedule.cpp
  request_checks.cpp
  request_envelope.cpp
  refine_figures.cpp
  generator.cpp
  self_test.cpp
)
