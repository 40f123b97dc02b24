<?xml version="1.0" encoding="UTF-8"?>
<!-- unprotected_left: one signalised junction C (single lane per approach, so left turns
     get a permissive green 'g' and must yield to oncoming straight traffic).
     SS is the start of a short ego-only feeder that joins the south arm at S. -->
<nodes xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/nodes_file.xsd">
    <node id="C"  x="0.0"    y="0.0"    type="traffic_light" tl="C"/>
    <node id="N"  x="0.0"    y="400.0"  type="priority"/>
    <node id="S"  x="0.0"    y="-400.0" type="priority"/>
    <node id="E"  x="400.0"  y="0.0"    type="priority"/>
    <node id="W"  x="-400.0" y="0.0"    type="priority"/>
    <node id="SS" x="0.0"    y="-500.0" type="priority"/>
</nodes>
