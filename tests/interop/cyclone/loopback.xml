<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Cyclone DDS configuration of meshsense-cyclone-peer: the same network discipline as our own
  participants (deploy/qos/meshsense.xml). Loopback only (127.0.0.1), no multicast at all, discovery
  by unicast to the well-known ports of participant indices 0-47 on 127.0.0.1 (Fast DDS takes
  consecutive participant ids, and its initial peers probe 48 of them), and a well-known port of our
  own (ParticipantIndex auto) so that Fast DDS's initial peers find us too. Nothing leaves the host.
-->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface address="127.0.0.1" />
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>47</MaxAutoParticipantIndex>
      <Peers>
        <Peer Address="127.0.0.1" />
      </Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
