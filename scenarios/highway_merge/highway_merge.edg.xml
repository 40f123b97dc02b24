<?xml version="1.0" encoding="UTF-8"?>
<!-- highway_merge: motorway 120 km/h, ramp 80 km/h. "acc" has the acceleration lane as lane 0. -->
<edges xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/edges_file.xsd">
    <edge id="hw_in"  from="H0" to="M0" priority="3" numLanes="2" speed="33.33"/>
    <edge id="acc"    from="M0" to="M1" priority="3" numLanes="3" speed="33.33"/>
    <edge id="hw_out" from="M1" to="H1" priority="3" numLanes="2" speed="33.33"/>
    <edge id="ramp_feed" from="RF" to="R0" priority="1" numLanes="1" speed="22.22"/>
    <edge id="ramp"   from="R0" to="M0" priority="1" numLanes="1" speed="22.22"
          shape="-420.00,-95.00 -300.00,-63.00 -200.00,-37.00 -120.00,-18.60 -60.00,-9.40 0.00,-6.40"/>
</edges>
