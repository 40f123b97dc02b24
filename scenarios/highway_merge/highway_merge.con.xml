<?xml version="1.0" encoding="UTF-8"?>
<!-- highway_merge: the ramp feeds the acceleration lane (acc_0); acc_0 has no successor,
     so ramp vehicles must change into acc_1 before M1. -->
<connections xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/connections_file.xsd">
    <connection from="hw_in" to="acc" fromLane="0" toLane="1"/>
    <connection from="hw_in" to="acc" fromLane="1" toLane="2"/>
    <connection from="ramp"  to="acc" fromLane="0" toLane="0"/>
    <connection from="acc" to="hw_out" fromLane="1" toLane="0"/>
    <connection from="acc" to="hw_out" fromLane="2" toLane="1"/>
</connections>
