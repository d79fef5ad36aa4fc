<?xml version="1.0" encoding="UTF-8" ?>
<!-- palm, Cyclone DDS 0.10: discovery by unicast to a peer list, no multicast at all, 1 s lease.
     The participant index is chosen from 0..15 (auto) so that peers find the discovery ports of a
     host's participants; each peer address is tried on the ports of indices 0..15 (Fast DDS's
     palm.participant.unicast does the same). palm replaces the PALM_PEERS line by one Peer element per
     address of the node's --peers (127.0.0.1 when none). -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>15</MaxAutoParticipantIndex>
      <Peers>
        <!--PALM_PEERS-->
      </Peers>
      <LeaseDuration>1s</LeaseDuration>
      <SPDPInterval>100ms</SPDPInterval>
    </Discovery>
  </Domain>
</CycloneDDS>
