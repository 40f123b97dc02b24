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

<net version="1.20" junctionCornerDetail="5" limitTurnSpeed="5.50" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/net_file.xsd">

    <location netOffset="0.00,0.00" convBoundary="0.00,0.00,3000.00,0.00" origBoundary="0.00,0.00,3000.00,0.00" projParameter="!"/>

    <edge id="east" from="A" to="B" priority="1">
        <lane id="east_0" index="0" speed="25.00" length="3000.00" shape="0.00,-1.60 3000.00,-1.60"/>
    </edge>
    <edge id="west" from="B" to="A" priority="1">
        <lane id="west_0" index="0" speed="25.00" length="3000.00" shape="3000.00,1.60 0.00,1.60"/>
    </edge>

    <junction id="A" type="dead_end" x="0.00" y="0.00" incLanes="west_0" intLanes="" shape="0.00,0.00 0.00,3.20 0.00,0.00"/>
    <junction id="B" type="dead_end" x="3000.00" y="0.00" incLanes="east_0" intLanes="" shape="3000.00,0.00 3000.00,-3.20 3000.00,0.00"/>

</net>
