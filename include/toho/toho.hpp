#pragma once
// The whole public API of toho-vk.
#include "toho/backend.hpp"
#include "toho/body.hpp"
#include "toho/body_ops.hpp"
#include "toho/body_pose.hpp"
#include "toho/body_rig.hpp"
#include "toho/context.hpp"
#include "toho/device_caps.hpp"
#include "toho/decoder.hpp"
#include "toho/default_model.hpp"
#include "toho/error.hpp"
#include "toho/generator.hpp"
#include "toho/inbetween.hpp"
#include "toho/inr_ops.hpp"
#include "toho/linear.hpp"
#include "toho/model.hpp"
#include "toho/model_envelope.hpp"
#include "toho/motion_export.hpp"
#include "toho/npy.hpp"
#include "toho/npz.hpp"
#include "toho/object.hpp"
#include "toho/object_ops.hpp"
#include "toho/philox.hpp"
#include "toho/request_ops.hpp"
#include "toho/rotation.hpp"
#include "toho/scene_support.hpp"
#include "toho/self_test.hpp"
#include "toho/tau_schedule.hpp"
#include "toho/tensor.hpp"

namespace toho {
const char* version();
}
