<?xml version="1.0" encoding="UTF-8"?>
<!-- car_following: one straight two-way rural road of 3000 m. -->
<nodes xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/nodes_file.xsd">
    <node id="A" x="0.0" y="0.0" type="priority"/>
    <node id="B" x="3000.0" y="0.0" type="priority"/>
</nodes>
