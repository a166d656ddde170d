<?xml version="1.0" encoding="UTF-8"?>
<!--
  The QoS of every respgate topic (wire version 1) as an OMG DDS-XML QoS profile library (DDS
  Consolidated XML Syntax 1.0), for a LINAC vendor's or a monitor's own DDS, whatever its vendor.
  The values are those of respgate's own code (ipc/qos.cpp); docs/integration.md explains each.
  A writer and a reader of one topic use the same profile: the pair is guaranteed to match.
  Every sample is XCDR2 (the types are @appendable): request XCDR2_DATA_REPRESENTATION.
  Cyclone DDS 0.10 reads no QoS XML: a Cyclone client sets the same QoS in code
  (examples/linac-client/ does).
-->
<dds xmlns="http://www.omg.org/spec/DDS-XML"
     xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:schemaLocation="http://www.omg.org/spec/DDS-XML http://www.omg.org/spec/DDS-XML/20180101/dds-xml-1.0.xsd">
  <qos_library name="respgate_v1">
    <!-- respgate_v1_GatingDecision at 20 Hz (frame period 50 ms): deadline 2 periods, lease 3 periods.
         At another rate F Hz: deadline 2000/F ms, lease 3000/F ms, the deadline always the shorter. -->
    <qos_profile name="GatingDecision">
      <datawriter_qos>
        <reliability><kind>RELIABLE_RELIABILITY_QOS</kind><max_blocking_time><sec>0</sec><nanosec>1000000</nanosec></max_blocking_time></reliability>
        <history><kind>KEEP_LAST_HISTORY_QOS</kind><depth>1</depth></history>
        <durability><kind>TRANSIENT_LOCAL_DURABILITY_QOS</kind></durability>
        <durability_service><history_kind>KEEP_LAST_HISTORY_QOS</history_kind><history_depth>1</history_depth></durability_service>
        <deadline><period><sec>0</sec><nanosec>100000000</nanosec></period></deadline>
        <liveliness><kind>MANUAL_BY_TOPIC_LIVELINESS_QOS</kind><lease_duration><sec>0</sec><nanosec>150000000</nanosec></lease_duration></liveliness>
        <representation><value><element>XCDR2_DATA_REPRESENTATION</element></value></representation>
      </datawriter_qos>
      <datareader_qos>
        <reliability><kind>RELIABLE_RELIABILITY_QOS</kind><max_blocking_time><sec>0</sec><nanosec>1000000</nanosec></max_blocking_time></reliability>
        <history><kind>KEEP_LAST_HISTORY_QOS</kind><depth>1</depth></history>
        <durability><kind>TRANSIENT_LOCAL_DURABILITY_QOS</kind></durability>
        <deadline><period><sec>0</sec><nanosec>100000000</nanosec></period></deadline>
        <liveliness><kind>MANUAL_BY_TOPIC_LIVELINESS_QOS</kind><lease_duration><sec>0</sec><nanosec>150000000</nanosec></lease_duration></liveliness>
        <representation><value><element>XCDR2_DATA_REPRESENTATION</element></value></representation>
      </datareader_qos>
    </qos_profile>
    <!-- A GatingDecision reader that matches a daemon at any frame rate down to 1 Hz (a reader may
         request a longer deadline and lease than offered): respgate-linac and respgatectl monitor
         use it, and check each decision's age against their own deadline instead. -->
    <qos_profile name="GatingDecisionAnyRate">
      <datareader_qos>
        <reliability><kind>RELIABLE_RELIABILITY_QOS</kind><max_blocking_time><sec>0</sec><nanosec>1000000</nanosec></max_blocking_time></reliability>
        <history><kind>KEEP_LAST_HISTORY_QOS</kind><depth>1</depth></history>
        <durability><kind>TRANSIENT_LOCAL_DURABILITY_QOS</kind></durability>
        <deadline><period><sec>2</sec><nanosec>0</nanosec></period></deadline>
        <liveliness><kind>MANUAL_BY_TOPIC_LIVELINESS_QOS</kind><lease_duration><sec>3</sec><nanosec>0</nanosec></lease_duration></liveliness>
        <representation><value><element>XCDR2_DATA_REPRESENTATION</element></value></representation>
      </datareader_qos>
    </qos_profile>
    <!-- respgate_v1_DaemonStatus: the newest status per room, also for a late joiner. -->
    <qos_profile name="DaemonStatus">
      <datawriter_qos>
        <reliability><kind>RELIABLE_RELIABILITY_QOS</kind><max_blocking_time><sec>0</sec><nanosec>1000000</nanosec></max_blocking_time></reliability>
        <history><kind>KEEP_LAST_HISTORY_QOS</kind><depth>1</depth></history>
        <durability><kind>TRANSIENT_LOCAL_DURABILITY_QOS</kind></durability>
        <durability_service><history_kind>KEEP_LAST_HISTORY_QOS</history_kind><history_depth>1</history_depth></durability_service>
        <representation><value><element>XCDR2_DATA_REPRESENTATION</element></value></representation>
      </datawriter_qos>
      <datareader_qos>
        <reliability><kind>RELIABLE_RELIABILITY_QOS</kind><max_blocking_time><sec>0</sec><nanosec>1000000</nanosec></max_blocking_time></reliability>
        <history><kind>KEEP_LAST_HISTORY_QOS</kind><depth>1</depth></history>
        <durability><kind>TRANSIENT_LOCAL_DURABILITY_QOS</kind></durability>
        <representation><value><element>XCDR2_DATA_REPRESENTATION</element></value></representation>
      </datareader_qos>
    </qos_profile>
    <!-- respgate_v1_RespiratorySample: every frame's signals, for monitors and recorders. -->
    <qos_profile name="RespiratorySample">
      <datawriter_qos>
        <reliability><kind>RELIABLE_RELIABILITY_QOS</kind><max_blocking_time><sec>0</sec><nanosec>1000000</nanosec></max_blocking_time></reliability>
        <history><kind>KEEP_LAST_HISTORY_QOS</kind><depth>32</depth></history>
        <durability><kind>VOLATILE_DURABILITY_QOS</kind></durability>
        <representation><value><element>XCDR2_DATA_REPRESENTATION</element></value></representation>
      </datawriter_qos>
      <datareader_qos>
        <reliability><kind>RELIABLE_RELIABILITY_QOS</kind><max_blocking_time><sec>0</sec><nanosec>1000000</nanosec></max_blocking_time></reliability>
        <history><kind>KEEP_LAST_HISTORY_QOS</kind><depth>32</depth></history>
        <durability><kind>VOLATILE_DURABILITY_QOS</kind></durability>
        <representation><value><element>XCDR2_DATA_REPRESENTATION</element></value></representation>
      </datareader_qos>
    </qos_profile>
    <!-- respgate_v1_Command: per (room_id, issuer) instance; the daemon's reader bounds issuers and samples. -->
    <qos_profile name="Command">
      <datawriter_qos>
        <reliability><kind>RELIABLE_RELIABILITY_QOS</kind><max_blocking_time><sec>0</sec><nanosec>100000000</nanosec></max_blocking_time></reliability>
        <history><kind>KEEP_LAST_HISTORY_QOS</kind><depth>4</depth></history>
        <durability><kind>VOLATILE_DURABILITY_QOS</kind></durability>
        <destination_order><kind>BY_RECEPTION_TIMESTAMP_DESTINATIONORDER_QOS</kind></destination_order>
        <representation><value><element>XCDR2_DATA_REPRESENTATION</element></value></representation>
      </datawriter_qos>
      <datareader_qos>
        <reliability><kind>RELIABLE_RELIABILITY_QOS</kind><max_blocking_time><sec>0</sec><nanosec>100000000</nanosec></max_blocking_time></reliability>
        <history><kind>KEEP_LAST_HISTORY_QOS</kind><depth>4</depth></history>
        <durability><kind>VOLATILE_DURABILITY_QOS</kind></durability>
        <destination_order><kind>BY_RECEPTION_TIMESTAMP_DESTINATIONORDER_QOS</kind></destination_order>
        <representation><value><element>XCDR2_DATA_REPRESENTATION</element></value></representation>
        <resource_limits><max_samples>262144</max_samples><max_instances>65536</max_instances><max_samples_per_instance>4</max_samples_per_instance></resource_limits>
      </datareader_qos>
    </qos_profile>
    <!-- respgate_v1_Disarm: keyless, one instance; a reader never rejects a sample. -->
    <qos_profile name="Disarm">
      <datawriter_qos>
        <reliability><kind>RELIABLE_RELIABILITY_QOS</kind><max_blocking_time><sec>0</sec><nanosec>100000000</nanosec></max_blocking_time></reliability>
        <history><kind>KEEP_LAST_HISTORY_QOS</kind><depth>64</depth></history>
        <durability><kind>VOLATILE_DURABILITY_QOS</kind></durability>
        <representation><value><element>XCDR2_DATA_REPRESENTATION</element></value></representation>
      </datawriter_qos>
      <datareader_qos>
        <reliability><kind>RELIABLE_RELIABILITY_QOS</kind><max_blocking_time><sec>0</sec><nanosec>100000000</nanosec></max_blocking_time></reliability>
        <history><kind>KEEP_LAST_HISTORY_QOS</kind><depth>64</depth></history>
        <durability><kind>VOLATILE_DURABILITY_QOS</kind></durability>
        <representation><value><element>XCDR2_DATA_REPRESENTATION</element></value></representation>
      </datareader_qos>
    </qos_profile>
    <!-- respgate_v1_CommandAck: per (room_id, issuer) instance. -->
    <qos_profile name="CommandAck">
      <datawriter_qos>
        <reliability><kind>RELIABLE_RELIABILITY_QOS</kind><max_blocking_time><sec>0</sec><nanosec>1000000</nanosec></max_blocking_time></reliability>
        <history><kind>KEEP_LAST_HISTORY_QOS</kind><depth>16</depth></history>
        <durability><kind>VOLATILE_DURABILITY_QOS</kind></durability>
        <representation><value><element>XCDR2_DATA_REPRESENTATION</element></value></representation>
      </datawriter_qos>
      <datareader_qos>
        <reliability><kind>RELIABLE_RELIABILITY_QOS</kind><max_blocking_time><sec>0</sec><nanosec>1000000</nanosec></max_blocking_time></reliability>
        <history><kind>KEEP_LAST_HISTORY_QOS</kind><depth>16</depth></history>
        <durability><kind>VOLATILE_DURABILITY_QOS</kind></durability>
        <representation><value><element>XCDR2_DATA_REPRESENTATION</element></value></representation>
      </datareader_qos>
    </qos_profile>
    <!-- The publisher and subscriber of one room: partition respgate.ROOM (here room1). A
         monitor of every room subscribes in respgate.* and never publishes there. -->
    <qos_profile name="Room_room1">
      <publisher_qos>
        <partition><name><element>respgate.room1</element></name></partition>
      </publisher_qos>
      <subscriber_qos>
        <partition><name><element>respgate.room1</element></name></partition>
      </subscriber_qos>
    </qos_profile>
  </qos_library>
</dds>
