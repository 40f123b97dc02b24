<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-16T13:50:14.709005+00:00 by Eclipse SUMO netconvert 1.28.0
<netconvertConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="/work/main/scenarios/4way_stop/4way_stop.nod.xml"/>
        <edge-files value="/work/main/scenarios/4way_stop/4way_stop.edg.xml"/>
    </input>

    <output>
        <output-file value="/work/main/scenarios/4way_stop/4way_stop.net.tmp16603.xml"/>
    </output>

    <processing>
        <offset.disable-normalization value="true"/>
    </processing>

    <building_defaults>
        <default.junctions.radius value="9"/>
    </building_defaults>

    <junctions>
        <no-turnarounds value="true"/>
    </junctions>

</netconvertConfiguration>
-->

<net version="1.20" junctionCornerDetail="5" limitTurnSpeed="5.50" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/net_file.xsd">

    <location netOffset="0.00,0.00" convBoundary="-350.00,-450.00,350.00,350.00" origBoundary="-350.00,-450.00,350.00,350.00" projParameter="!"/>

    <edge id=":C_0" function="internal">
        <lane id=":C_0_0" index="0" speed="8.73" length="17.10" shape="-1.60,12.20 -2.26,7.56 -4.25,4.25 -7.56,2.26 -12.20,1.60"/>
    </edge>
    <edge id=":C_1" function="internal">
        <lane id=":C_1_0" index="0" speed="13.89" length="24.40" shape="-1.60,12.20 -1.60,-12.20"/>
    </edge>
    <edge id=":C_2" function="internal">
        <lane id=":C_2_0" index="0" speed="9.90" length="22.26" shape="-1.60,12.20 -0.74,6.16 1.85,1.85 6.16,-0.74 12.20,-1.60"/>
    </edge>
    <edge id=":C_3" function="internal">
        <lane id=":C_3_0" index="0" speed="8.73" length="17.10" shape="12.20,1.60 7.56,2.26 4.25,4.25 2.26,7.56 1.60,12.20"/>
    </edge>
    <edge id=":C_4" function="internal">
        <lane id=":C_4_0" index="0" speed="13.89" length="24.40" shape="12.20,1.60 -12.20,1.60"/>
    </edge>
    <edge id=":C_5" function="internal">
        <lane id=":C_5_0" index="0" speed="9.90" length="22.26" shape="12.20,1.60 6.16,0.74 1.85,-1.85 -0.74,-6.16 -1.60,-12.20"/>
    </edge>
    <edge id=":C_6" function="internal">
        <lane id=":C_6_0" index="0" speed="8.73" length="17.10" shape="1.60,-12.20 2.26,-7.56 4.25,-4.25 7.56,-2.26 12.20,-1.60"/>
    </edge>
    <edge id=":C_7" function="internal">
        <lane id=":C_7_0" index="0" speed="13.89" length="24.40" shape="1.60,-12.20 1.60,12.20"/>
    </edge>
    <edge id=":C_8" function="internal">
        <lane id=":C_8_0" index="0" speed="9.90" length="22.26" shape="1.60,-12.20 0.74,-6.16 -1.85,-1.85 -6.16,0.74 -12.20,1.60"/>
    </edge>
    <edge id=":C_9" function="internal">
        <lane id=":C_9_0" index="0" speed="8.73" length="17.10" shape="-12.20,-1.60 -7.56,-2.26 -4.25,-4.25 -2.26,-7.56 -1.60,-12.20"/>
    </edge>
    <edge id=":C_10" function="internal">
        <lane id=":C_10_0" index="0" speed="13.89" length="24.40" shape="-12.20,-1.60 12.20,-1.60"/>
    </edge>
    <edge id=":C_11" function="internal">
        <lane id=":C_11_0" index="0" speed="9.90" length="22.26" shape="-12.20,-1.60 -6.16,-0.74 -1.85,1.85 0.74,6.16 1.60,12.20"/>
    </edge>
    <edge id=":S_0" function="internal">
        <lane id=":S_0_0" index="0" speed="13.89" length="3.00" shape="1.60,-351.50 1.60,-348.50"/>
    </edge>

    <edge id="C2E" from="C" to="E" priority="1">
        <lane id="C2E_0" index="0" speed="13.89" length="337.80" shape="12.20,-1.60 350.00,-1.60"/>
    </edge>
    <edge id="C2N" from="C" to="N" priority="1">
        <lane id="C2N_0" index="0" speed="13.89" length="337.80" shape="1.60,12.20 1.60,350.00"/>
    </edge>
    <edge id="C2S" from="C" to="S" priority="1">
        <lane id="C2S_0" index="0" speed="13.89" length="336.30" shape="-1.60,-12.20 -1.60,-348.50"/>
    </edge>
    <edge id="C2W" from="C" to="W" priority="1">
        <lane id="C2W_0" index="0" speed="13.89" length="337.80" shape="-12.20,1.60 -350.00,1.60"/>
    </edge>
    <edge id="E2C" from="E" to="C" priority="1">
        <lane id="E2C_0" index="0" speed="13.89" length="337.80" shape="350.00,1.60 12.20,1.60"/>
    </edge>
    <edge id="N2C" from="N" to="C" priority="1">
        <lane id="N2C_0" index="0" speed="13.89" length="337.80" shape="-1.60,350.00 -1.60,12.20"/>
    </edge>
    <edge id="S2C" from="S" to="C" priority="1">
        <lane id="S2C_0" index="0" speed="13.89" length="336.30" shape="1.60,-348.50 1.60,-12.20"/>
    </edge>
    <edge id="SS2S" from="SS" to="S" priority="1">
        <lane id="SS2S_0" index="0" speed="13.89" length="98.50" shape="1.60,-450.00 1.60,-351.50"/>
    </edge>
    <edge id="W2C" from="W" to="C" priority="1">
        <lane id="W2C_0" index="0" speed="13.89" length="337.80" shape="-350.00,-1.60 -12.20,-1.60"/>
    </edge>

    <junction id="C" type="allway_stop" x="0.00" y="0.00" incLanes="N2C_0 E2C_0 S2C_0 W2C_0" intLanes=":C_0_0 :C_1_0 :C_2_0 :C_3_0 :C_4_0 :C_5_0 :C_6_0 :C_7_0 :C_8_0 :C_9_0 :C_10_0 :C_11_0" shape="-3.20,12.20 3.20,12.20 3.45,9.45 4.20,7.20 5.45,5.45 7.20,4.20 9.45,3.45 12.20,3.20 12.20,-3.20 9.45,-3.45 7.20,-4.20 5.45,-5.45 4.20,-7.20 3.45,-9.45 3.20,-12.20 -3.20,-12.20 -3.45,-9.45 -4.20,-7.20 -5.45,-5.45 -7.20,-4.20 -9.45,-3.45 -12.20,-3.20 -12.20,3.20 -9.45,3.45 -7.20,4.20 -5.45,5.45 -4.20,7.20 -3.45,9.45" radius="9.00">
        <request index="0"  response="000100010000" foes="000100010000" cont="0"/>
        <request index="1"  response="111100110000" foes="111100110000" cont="0"/>
        <request index="2"  response="110011110000" foes="110011110000" cont="0"/>
        <request index="3"  response="100010000000" foes="100010000000" cont="0"/>
        <request index="4"  response="100110000111" foes="100110000111" cont="0"/>
        <request index="5"  response="011110000110" foes="011110000110" cont="0"/>
        <request index="6"  response="010000000100" foes="010000000100" cont="0"/>
        <request index="7"  response="110000111100" foes="110000111100" cont="0"/>
        <request index="8"  response="110000110011" foes="110000110011" cont="0"/>
        <request index="9"  response="000000100010" foes="000000100010" cont="0"/>
        <request index="10" response="000111100110" foes="000111100110" cont="0"/>
        <request index="11" response="000110011110" foes="000110011110" cont="0"/>
    </junction>
    <junction id="E" type="dead_end" x="350.00" y="0.00" incLanes="C2E_0" intLanes="" shape="350.00,0.00 350.00,-3.20 350.00,0.00"/>
    <junction id="N" type="dead_end" x="0.00" y="350.00" incLanes="C2N_0" intLanes="" shape="0.00,350.00 3.20,350.00 0.00,350.00"/>
    <junction id="S" type="priority" x="0.00" y="-350.00" incLanes="C2S_0 SS2S_0" intLanes=":S_0_0" shape="-3.20,-348.50 3.20,-348.50 3.20,-351.50 0.00,-351.50" radius="1.50">
        <request index="0" response="0" foes="0" cont="0"/>
    </junction>
    <junction id="SS" type="dead_end" x="0.00" y="-450.00" incLanes="" intLanes="" shape="0.00,-450.00 3.20,-450.00"/>
    <junction id="W" type="dead_end" x="-350.00" y="0.00" incLanes="C2W_0" intLanes="" shape="-350.00,0.00 -350.00,3.20 -350.00,0.00"/>

    <connection from="E2C" to="C2N" fromLane="0" toLane="0" via=":C_3_0" dir="r" state="w"/>
    <connection from="E2C" to="C2W" fromLane="0" toLane="0" via=":C_4_0" dir="s" state="w"/>
    <connection from="E2C" to="C2S" fromLane="0" toLane="0" via=":C_5_0" dir="l" state="w"/>
    <connection from="N2C" to="C2W" fromLane="0" toLane="0" via=":C_0_0" dir="r" state="w"/>
    <connection from="N2C" to="C2S" fromLane="0" toLane="0" via=":C_1_0" dir="s" state="w"/>
    <connection from="N2C" to="C2E" fromLane="0" toLane="0" via=":C_2_0" dir="l" state="w"/>
    <connection from="S2C" to="C2E" fromLane="0" toLane="0" via=":C_6_0" dir="r" state="w"/>
    <connection from="S2C" to="C2N" fromLane="0" toLane="0" via=":C_7_0" dir="s" state="w"/>
    <connection from="S2C" to="C2W" fromLane="0" toLane="0" via=":C_8_0" dir="l" state="w"/>
    <connection from="SS2S" to="S2C" fromLane="0" toLane="0" via=":S_0_0" dir="s" state="M"/>
    <connection from="W2C" to="C2S" fromLane="0" toLane="0" via=":C_9_0" dir="r" state="w"/>
    <connection from="W2C" to="C2E" fromLane="0" toLane="0" via=":C_10_0" dir="s" state="w"/>
    <connection from="W2C" to="C2N" fromLane="0" toLane="0" via=":C_11_0" dir="l" state="w"/>

    <connection from=":C_0" to="C2W" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":C_1" to="C2S" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C_2" to="C2E" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":C_3" to="C2N" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":C_4" to="C2W" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C_5" to="C2S" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":C_6" to="C2E" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":C_7" to="C2N" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C_8" to="C2W" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":C_9" to="C2S" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":C_10" to="C2E" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C_11" to="C2N" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":S_0" to="S2C" fromLane="0" toLane="0" dir="s" state="M"/>

</net>
