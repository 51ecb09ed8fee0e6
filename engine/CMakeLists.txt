# Vulkan plumbing: instance, device and queue, capabilities, memory, pipelines, hazards, commands.
toho_layer(toho_engine DEPENDS Vulkan::Vulkan SOURCES
  vk_result.cpp
  device_caps.cpp
  instance.cpp
  device_selection.cpp
  context.cpp
  range_allocator.cpp
  buffer_arena.cpp
  pipeline_cache.cpp
  hazard_tracker.cpp
  command_stream.cpp
)
