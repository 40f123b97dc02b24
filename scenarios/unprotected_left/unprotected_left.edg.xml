<?xml version="1.0" encoding="UTF-8"?>
<!-- unprotected_left: one lane per direction, 50 km/h; north-south is the busier road. -->
<edges xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/edges_file.xsd">
    <edge id="SS2S" from="SS" to="S" priority="2" numLanes="1" speed="13.89"/>
    <edge id="S2C" from="S" to="C" priority="2" numLanes="2" speed="13.89"/>
    <edge id="C2S" from="C" to="S" priority="2" numLanes="2" speed="13.89"/>
    <edge id="N2C" from="N" to="C" priority="2" numLanes="2" speed="13.89"/>
    <edge id="C2N" from="C" to="N" priority="2" numLanes="2" speed="13.89"/>
    <edge id="E2C" from="E" to="C" priority="1" numLanes="1" speed="13.89"/>
    <edge id="C2E" from="C" to="E" priority="1" numLanes="1" speed="13.89"/>
    <edge id="W2C" from="W" to="C" priority="1" numLanes="1" speed="13.89"/>
    <edge id="C2W" from="C" to="W" priority="1" numLanes="1" speed="13.89"/>
</edges>
