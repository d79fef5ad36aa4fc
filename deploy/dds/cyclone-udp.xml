<?xml version="1.0" encoding="UTF-8" ?>
<!-- palm, Cyclone DDS 0.10: UDP only (Cyclone uses no shared memory unless told to), multicast discovery, 1 s lease. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <Discovery>
      <LeaseDuration>1s</LeaseDuration>
      <SPDPInterval>100ms</SPDPInterval>
    </Discovery>
  </Domain>
</CycloneDDS>
