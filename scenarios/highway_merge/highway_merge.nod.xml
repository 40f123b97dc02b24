<?xml version="1.0" encoding="UTF-8"?>
<!-- highway_merge: two-lane motorway with an on-ramp. The ramp joins at M0 as a third
     (acceleration) lane that ends at M1 (250 m later, lane drop).
     RF is the start of a short ego-only feeder in front of the ramp. -->
<nodes xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/nodes_file.xsd">
    <node id="H0" x="-1200.0" y="0.0"   type="priority"/>
    <node id="M0" x="0.0"     y="0.0"   type="priority"/>
    <node id="M1" x="250.0"   y="0.0"   type="priority"/>
    <node id="H1" x="1500.0"  y="0.0"   type="priority"/>
    <node id="R0" x="-420.0"  y="-95.0" type="priority"/>
    <node id="RF" x="-570.0"  y="-125.0" type="priority"/>
</nodes>
