<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-16T13:52:06.679755+00:00 by Eclipse SUMO netconvert 1.28.0
<netconvertConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="/work/main/scenarios/car_following/car_following.nod.xml"/>
        <edge-files value="/work/main/scenarios/car_following/car_following.edg.xml"/>
    </input>

    <output>
        <output-file value="/work/main/scenarios/car_following/car_following.net.tmp16968.xml"/>
    </output>

    <processing>
        <offset.disable-normalization value="true"/>
    </processing>

    <junctions>
        <no-turnarounds value="true"/>
    </junctions>

</netconvertConfiguration>
-->

<net version="1.20" junctionCornerDetail="5" limitTurnSpe