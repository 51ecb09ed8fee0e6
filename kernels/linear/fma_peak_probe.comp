#version 450
// Peak arithmetic probe: CHAINS independent vec4 FMA chains per invocation, no memory traffic
// in the loop. FLOPs = invocations * iterations * CHAINS * 4 lanes * 2. The result is stored
// so that the loop cannot be removed.
#extension GL_EXT_control_flow_attributes : require

layout(local_size_x_id = 0) in;
layout(constant_id = 1) const uint CHAINS = 8;

layout(std430, binding = 0) writeonly buffer Sink { vec4 sink[]; };
layout(push_constant) uniform ProbePush { uint iterations; uint invocations; } pc;

void main() {
  const uint id = gl_GlobalInvocationID.x;
  if (id >= pc.invocations) return;
  vec4 chain[CHAINS];
  [[unroll]] for (uint c = 0u; c < CHAINS; ++c) chain[c] = vec4(float(id + c) * 1e-7);
  const vec4 m = vec4(0.999999);
  const vec4 a = vec4(1e-7);
  for (uint it = 0u; it < pc.iterations; ++it) {
    [[unroll]] for (uint c = 0u; c < CHAINS; ++c) chain[c] = fma(chain[c], m, a);
  }
  vec4 sum = vec4(0.0);
  [[unroll]] for (uint c = 0u; c < CHAINS; ++c) sum += chain[c];
  sink[id] = sum;
}
