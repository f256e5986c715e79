#pragma once
/// Umbrella header of the Cyclone DDS wrapper (no Cyclone header included).
#include "quadsmc/dds/entity.hpp"
#include "quadsmc/dds/error.hpp"
#include "quadsmc/dds/participant.hpp"
#include "quadsmc/dds/qos.hpp"
#include "quadsmc/dds/status.hpp"
#include "quadsmc/dds/topic.hpp"
#include "quadsmc/dds/waitset.hpp"
