#include "client_qos.h"

#include <stdio.h>

dds_qos_t* decision_reader_qos(double frame_rate_hz) {
  if (!(frame_rate_hz > 0.0)) return NULL;
  const dds_duration_t period_ns = (dds_duration_t)(1e9 / frame_rate_hz);
  dds_qos_t* qos = dds_create_qos();
  if (qos == NULL) return NULL;
  dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_MSECS(1));
  dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 1);
  // Transient-local: the newest decision arrives as soon as the reader matches.
  dds_qset_durability(qos, DDS_DURABILITY_TRANSIENT_LOCAL);
  // The daemon offers a deadline of 2 frame periods and a lease of 3: request the same, so that
  // a silent daemon is reported after 2 periods (deadline) and lost after 3 (liveliness).
  dds_qset_deadline(qos, 2 * period_ns);
  dds_qset_liveliness(qos, DDS_LIVELINESS_MANUAL_BY_TOPIC, 3 * period_ns);
  // respgate's types are @appendable: every sample on the wire is XCDR2.
  const dds_data_representation_id_t xcdr2[] = {DDS_DATA_REPRESENTATION_XCDR2};
  dds_qset_data_representation(qos, 1, xcdr2);
  return qos;
}

dds_qos_t* room_subscriber_qos(const char* room) {
  char partition[80];
  snprintf(partition, sizeof partition, "respgate.%s", room);
  dds_qos_t* qos = dds_create_qos();
  if (qos != NULL) dds_qset_partition1(qos, partition);
  return qos;
}
