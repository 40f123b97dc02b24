<?xml version="1.0" encoding="UTF-8"?>
<!-- roundabout: single-lane roundabout (radius 18 m) with four arms of 350 m.
     Ring nodes r_s/r_e/r_n/r_w; SS is the start of a short ego-only feeder on the south arm. -->
<nodes xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/nodes_file.xsd">
    <node id="r_s" x="0.00" y="-18.00" type="priority"/>
    <node id="r_e" x="18.00" y="0.00" type="priority"/>
    <node id="r_n" x="0.00" y="18.00" type="priority"/>
    <node id="r_w" x="-18.00" y="0.00" type="priority"/>
    <node id="S" x="0.00" y="-368.00" type="priority"/>
    <node id="E" x="368.00" y="0.00" type="priority"/>
    <node id="N" x="0.00" y="368.00" type="priority"/>
    <node id="W" x="-368.00" y="0.00" type="priority"/>
    <node id="SS" x="0.00" y="-468.00" type="priority"/>
</nodes>
