<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-16T13:52:16.942391+00:00 by Eclipse SUMO netconvert 1.28.0
<netconvertConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="/work/main/scenarios/highway_merge/highway_merge.nod.xml"/>
        <edge-files value="/work/main/scenarios/highway_merge/highway_merge.edg.xml"/>
        <connection-files value="/work/main/scenarios/highway_merge/highway_merge.con.xml"/>
    </input>

    <output>
        <output-file value="/work/main/scenarios/highway_merge/highway_merge.net.tmp16980.xml"/>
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

    <location netOffset="0.00,0.00" convBoundary="-1200.00,-125.00,1500.00,0.00" origBoundary="-1200.00,-125.00,1500.00,0.00" projParameter="!"/>

    <edge id=":M0_0" function="internal">
        <lane id=":M0_0_0" index="0" speed="27.77" length="3.08" shape="-1.50,-8.08 1.58,-8.00"/>
    </edge>
    <edge id=":M0_1" function="internal">
        <lane id=":M0_1_0" index="0" speed="33.33" length="3.08" shape="-1.50,-4.80 1.58,-4.80"/>
        <lane id=":M0_1_1" index="1" speed="33.33" length="3.08" shape="-1.50,-1.60 1.58,-1.60"/>
    </edge>
    <edge id=":M1_0" function="internal">
        <lane id=":M1_0_0" index="0" speed="33.33" length="8.00" shape="246.00,-4.80 254.00,-4.80"/>
        <lane id=":M1_0_1" index="1" speed="33.33" length="8.00" shape="246.00,-1.60 254.00,-1.60"/>
    </edge>
    <edge id=":R0_0" function="internal">
        <lane id=":R0_0_0" index="0" speed="22.22" length="0.10" shape="-419.69,-96.57 -419.59,-96.55"/>
    </edge>

    <edge id="acc" from="M0" to="M1" priority="3">
        <lane id="acc_0" index="0" speed="33.33" length="244.42" acceleration="1" shape="1.58,-8.00 246.00,-8.00"/>
        <lane id="acc_1" index="1" speed="33.33" length="244.42" shape="1.58,-4.80 246.00,-4.80"/>
        <lane id="acc_2" index="2" speed="33.33" length="244.42" shape="1.58,-1.60 246.00,-1.60"/>
    </edge>
    <edge id="hw_in" from="H0" to="M0" priority="3">
        <lane id="hw_in_0" index="0" speed="33.33" length="1198.50" shape="-1200.00,-4.80 -1.50,-4.80"/>
        <lane id="hw_in_1" index="1" speed="33.33" length="1198.50" shape="-1200.00,-1.60 -1.50,-1.60"/>
    </edge>
    <edge id="hw_out" from="M1" to="H1" priority="3">
        <lane id="hw_out_0" index="0" speed="33.33" length="1246.00" shape="254.00,-4.80 1500.00,-4.80"/>
        <lane id="hw_out_1" index="1" speed="33.33" length="1246.00" shape="254.00,-1.60 1500.00,-1.60"/>
    </edge>
    <edge id="ramp" from="R0" to="M0" priority="1" shape="-420.00,-95.00 -300.00,-63.00 -200.00,-37.00 -120.00,-18.60 -60.00,-9.40 0.00,-6.40">
        <lane id="ramp_0" index="0" speed="22.22" length="428.47" shape="-419.59,-96.55 -299.59,-64.55 -199.62,-38.55 -119.70,-20.17 -59.84,-10.99 -1.50,-8.08"/>
    </edge>
    <edge id="ramp_feed" from="RF" to="R0" priority="1">
        <lane id="ramp_feed_0" index="0" speed="22.22" length="152.97" shape="-569.69,-126.57 -419.69,-96.57"/>
    </edge>

    <junction id="H0" type="dead_end" x="-1200.00" y="0.00" incLanes="" intLanes="" shape="-1200.00,0.00 -1200.00,-6.40"/>
    <junction id="H1" type="dead_end" x="1500.00" y="0.00" incLanes="hw_out_0 hw_out_1" intLanes="" shape="1500.00,-6.40 1500.00,0.00"/>
    <junction id="M0" type="priority" x="0.00" y="0.00" incLanes="ramp_0 hw_in_0 hw_in_1" intLanes=":M0_0_0 :M0_1_0 :M0_1_1" shape="1.58,0.00 1.58,-9.60 -1.42,-9.67 -1.58,-6.48 -1.50,-6.40 -1.50,0.00">
        <request index="0" response="000" foes="000" cont="0"/>
        <request index="1" response="000" foes="000" cont="0"/>
        <request index="2" response="000" foes="000" cont="0"/>
    </junction>
    <junction id="M1" type="priority" x="250.00" y="0.00" incLanes="acc_0 acc_1 acc_2" intLanes=":M1_0_0 :M1_0_1" shape="254.00,0.00 254.00,-6.40 250.97,-7.23 249.03,-8.77 247.79,-9.36 246.00,-9.60 246.00,0.00">
        <request index="0" response="00" foes="00" cont="0"/>
        <request index="1" response="00" foes="00" cont="0"/>
    </junction>
    <junction id="R0" type="priority" x="-420.00" y="-95.00" incLanes="ramp_feed_0" intLanes=":R0_0_0" shape="-420.00,-95.00 -419.18,-98.09 -419.37,-98.14">
        <request index="0" response="0" foes="0" cont="0"/>
    </junction>
    <junction id="RF" type="dead_end" x="-570.00" y="-125.00" incLanes="" intLanes="" shape="-570.00,-125.00 -569.37,-128.14"/>

    <connection from="acc" to="hw_out" fromLane="1" toLane="0" via=":M1_0_0" dir="s" state="M"/>
    <connection from="acc" to="hw_out" fromLane="2" toLane="1" via=":M1_0_1" dir="s" state="M"/>
    <connection from="hw_in" to="acc" fromLane="0" toLane="1" via=":M0_1_0" dir="s" state="M"/>
    <connection from="hw_in" to="acc" fromLane="1" toLane="2" via=":M0_1_1" dir="s" state="M"/>
    <connection from="ramp" to="acc" fromLane="0" toLane="0" via=":M0_0_0" dir="s" state="M"/>
    <connection from="ramp_feed" to="ramp" fromLane="0" toLane="0" via=":R0_0_0" dir="s" state="M"/>

    <connection from=":M0_0" to="acc" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":M0_1" to="acc" fromLane="0" toLane="1" dir="s" state="M"/>
    <connection from=":M0_1" to="acc" fromLane="1" toLane="2" dir="s" state="M"/>
    <connection from=":M1_0" to="hw_out" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":M1_0" to="hw_out" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":R0_0" to="ramp" fromLane="0" toLane="0" dir="s" state="M"/>

</net>
