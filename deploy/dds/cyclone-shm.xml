<?xml version="1.0" encoding="UTF-8" ?>
<!-- palm, Cyclone DDS 0.10, network "shm": as loopback (one host, 127.0.0.1 only, unicast discovery).
     Debian's Cyclone shares memory only through iceoryx and its RouDi daemon, which palm does not
     run: a Cyclone node of an shm run talks UDP on 127.0.0.1; the Fast DDS nodes share memory. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces><NetworkInterface name="lo"/></Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <!-- must be explicit without multicast: the default "none" picks random ports that unicast
           discovery cannot find -->
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>31</MaxAutoParticipantIndex>
      <Peers><Peer Address="127.0.0.1"/></Peers>
      <LeaseDuration>1s</LeaseDuration>
      <SPDPInterval>100ms</SPDPInterval>
    </Discovery>
  </Domain>
</CycloneDDS>
