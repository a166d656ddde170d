<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Cyclone DDS 0.10 configuration for a hospital site: a template.

  Every respgate host on the site (the daemon beside each LINAC, the LINAC interface, the
  consoles and the monitors) uses this one file, with two things filled in per host:

    @IFACE@  the name of the ONE network interface that carries gating traffic on this host
             (e.g. "ens4" on the treatment VLAN). Never the hospital's general-purpose
             interface, never "any": Cyclone would otherwise pick an interface by itself.
    @PEERS@  one <Peer address="..."/> per respgate host on the site (its address on that
             VLAN), this host included. Discovery is unicast only, so a host that is not
             listed here is never found, and nothing is sent anywhere else.

  Security is not in this file. Each identity (daemon-ROOM, linac-ROOM, console-ROOM,
  monitor) has a folder made by scripts/site-pki.sh holding a security.xml that contains only
  the <Security> element; Cyclone merges the two sources:

    CYCLONEDDS_URI=file:///etc/respgate/cyclonedds.xml,file:///etc/respgate/ID/security.xml

  (`cmake --install` puts this template at <prefix>/etc/respgate/cyclonedds.xml, the name the
  systemd units read; an edited copy there is never overwritten, the new template goes beside
  it as cyclonedds.xml.new.)

  A host without its security.xml runs unsecured: the production units refuse that.

  tests/network/ instantiates this template (substituting @IFACE@ and @PEERS@) for each
  network namespace of the multi-host fault test, so the file the test checks is this one.
-->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <General>
      <!-- One named interface. -->
      <Interfaces><NetworkInterface name="@IFACE@" /></Interfaces>
      <!-- Hospital networks rarely route multicast reliably, and multicast reaches every
           host on the segment: discovery and data go by unicast to the listed peers. -->
      <AllowMulticast>false</AllowMulticast>
      <!-- Small samples at 20 Hz: no need for large datagrams, which fragment at IP level
           (a lost fragment loses the whole datagram). -->
      <MaxMessageSize>1400B</MaxMessageSize>
    </General>
    <Discovery>
      <!-- Each process takes the first free participant index on its host; peers are probed
           on indices 0 .. MaxAutoParticipantIndex-1 (ports derive from the index). A host
           runs a few respgate processes: 10 leaves headroom without probing hundreds of
           ports on every peer. -->
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>10</MaxAutoParticipantIndex>
      <Peers>
        @PEERS@
      </Peers>
      <!-- A participant that stops announcing itself is dropped after this lease. The
           LINAC does not wait for it (it uses the writers' liveliness and the decision
           deadline, a few frame periods); the lease only bounds how long a dead peer's
           state is kept. -->
      <LeaseDuration>5s</LeaseDuration>
      <!-- How often a participant re-announces itself: a peer that restarts or a link that
           comes back is rediscovered within about this time. -->
      <SPDPInterval>1s</SPDPInterval>
    </Discovery>
    <Internal>
      <!-- Reliable writers ask for acknowledgements this often: a lost decision is
           repaired within about one heartbeat, less than a frame period. -->
      <HeartbeatInterval min="5ms" minsched="20ms" max="100ms">20ms</HeartbeatInterval>
      <!-- Answer a heartbeat that shows a gap at once (the default waits up to 10 ms). -->
      <NackDelay>0ms</NackDelay>
    </Internal>
    <Tracing>
      <!-- Warnings and errors to the daemon's stderr (the journal under systemd). -->
      <Verbosity>warning</Verbosity>
      <OutputFile>stderr</OutputFile>
    </Tracing>
  </Domain>
</CycloneDDS>
