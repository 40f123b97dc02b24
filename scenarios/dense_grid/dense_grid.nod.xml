<?xml version="1.0" encoding="UTF-8"?>
<!-- dense_grid: 3 x 3 grid, 130 m blocks, 300 m fringe arms. Junction Jij = column i, row j.
     Types: centre traffic_light; J00/J22 allway_stop; J10/J12 priority_stop (the north-south arterial in column 1 is major,
     east-west approaches have stop signs);
     J01/J21 right_before_left; J20/J02 priority. FS1F is the start of a short ego-only feeder. -->
<nodes xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/nodes_file.xsd">
    <node id="J00" x="0.0" y="0.0" type="allway_stop"/>
    <node id="J01" x="0.0" y="130.0" type="right_before_left"/>
    <node id="J02" x="0.0" y="260.0" type="priority"/>
    <node id="J10" x="130.0" y="0.0" type="priority_stop"/>
    <node id="J11" x="130.0" y="130.0" type="traffic_light" tl="J11"/>
    <node id="J12" x="130.0" y="260.0" type="priority_stop"/>
    <node id="J20" x="260.0" y="0.0" type="priority"/>
    <node id="J21" x="260.0" y="130.0" type="right_before_left"/>
    <node id="J22" x="260.0" y="260.0" type="allway_stop"/>
    <node id="FS0" x="0.0" y="-300.0" type="priority"/>
    <node id="FN0" x="0.0" y="560.0" type="priority"/>
    <node id="FW0" x="-300.0" y="0.0" type="priority"/>
    <node id="FE0" x="560.0" y="0.0" type="priority"/>
    <node id="FS1" x="130.0" y="-300.0" type="priority"/>
    <node id="FN1" x="130.0" y="560.0" type="priority"/>
    <node id="FW1" x="-300.0" y="130.0" type="priority"/>
    <node id="FE1" x="560.0" y="130.0" type="priority"/>
    <node id="FS2" x="260.0" y="-300.0" type="priority"/>
    <node id="FN2" x="260.0" y="560.0" type="priority"/>
    <node id="FW2" x="-300.0" y="260.0" type="priority"/>
    <node id="FE2" x="560.0" y="260.0" type="priority"/>
    <node id="FS1F" x="130.0" y="-420.0" type="priority"/>
</nodes>
