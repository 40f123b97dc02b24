<?xml version="1.0" encoding="UTF-8"?>
<!-- car_following: one lane per direction, 90 km/h; "east" carries the platoon, "west" is oncoming background traffic. -->
<edges xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/edges_file.xsd">
    <edge id="east" from="A" to="B" priority="1" numLanes="1" speed="25.00"/>
    <edge id="west" from="B" to="A" priority="1" numLanes="1" speed="25.00"/>
</edges>
