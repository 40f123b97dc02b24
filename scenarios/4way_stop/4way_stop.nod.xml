<?xml version="1.0" encoding="UTF-8"?>
<!-- 4way_stop: one all-way-stop junction C with four arms of 350 m.
     SS is the start of a short ego-only feeder that joins the south arm at S. -->
<nodes xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/nodes_file.xsd">
    <node id="C"  x="0.0"    y="0.0"    type="allway_stop"/>
    <node id="N"  x="0.0"    y="350.0"  type="priority"/>
    <node id="S"  x="0.0"    y="-350.0" type="priority"/>
    <node id="E"  x="350.0"  y="0.0"    type="priority"/>
    <node id="W"  x="-350.0" y="0.0"    type="priority"/>
    <node id="SS" x="0.0"    y="-450.0" type="priority"/>
</nodes>
