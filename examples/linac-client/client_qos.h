#pragma once
// The GatingDecision reader's QoS, as docs/integration.md and respgate-qos.xml (profile
// GatingDecision) give it, for a daemon running at frame_rate_hz.
#include <dds/dds.h>

// NULL when frame_rate_hz is not positive or no memory is left.
dds_qos_t* decision_reader_qos(double frame_rate_hz);
// The subscriber's QoS: the room's partition "respgate.ROOM". NULL when no memory is left.
dds_qos_t* room_subscriber_qos(const char* room);
