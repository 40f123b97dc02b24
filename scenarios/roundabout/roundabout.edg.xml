<?xml version="1.0" encoding="UTF-8"?>
<!-- roundabout: ring edges are counter-clockwise arcs (30 km/h); arms are one lane each way (50 km/h). -->
<edges xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/edges_file.xsd">
    <edge id="ring_se" from="r_s" to="r_e" priority="2" numLanes="1" speed="8.33" shape="0.00,-18.00 2.82,-17.78 5.56,-17.12 8.17,-16.04 10.58,-14.56 12.73,-12.73 14.56,-10.58 16.04,-8.17 17.12,-5.56 17.78,-2.82 18.00,0.00"/>
    <edge id="ring_en" from="r_e" to="r_n" priority="2" numLanes="1" speed="8.33" shape="18.00,0.00 17.78,2.82 17.12,5.56 16.04,8.17 14.56,10.58 12.73,12.73 10.58,14.56 8.17,16.04 5.56,17.12 2.82,17.78 0.00,18.00"/>
    <edge id="ring_nw" from="r_n" to="r_w" priority="2" numLanes="1" speed="8.33" shape="0.00,18.00 -2.82,17.78 -5.56,17.12 -8.17,16.04 -10.58,14.56 -12.73,12.73 -14.56,10.58 -16.04,8.17 -17.12,5.56 -17.78,2.82 -18.00,0.00"/>
    <edge id="ring_ws" from="r_w" to="r_s" priority="2" numLanes="1" speed="8.33" shape="-18.00,0.00 -17.78,-2.82 -17.12,-5.56 -16.04,-8.17 -14.56,-10.58 -12.73,-12.73 -10.58,-14.56 -8.17,-16.04 -5.56,-17.12 -2.82,-17.78 -0.00,-18.00"/>
    <edge id="S_in" from="S" to="r_s" priority="1" numLanes="1" speed="13.89"/>
    <edge id="S_out" from="r_s" to="S" priority="1" numLanes="1" speed="13.89"/>
    <edge id="E_in" from="E" to="r_e" priority="1" numLanes="1" speed="13.89"/>
    <edge id="E_out" from="r_e" to="E" priority="1" numLanes="1" speed="13.89"/>
    <edge id="N_in" from="N" to="r_n" priority="1" numLanes="1" speed="13.89"/>
    <edge id="N_out" from="r_n" to="N" priority="1" numLanes="1" speed="13.89"/>
    <edge id="W_in" from="W" to="r_w" priority="1" numLanes="1" speed="13.89"/>
    <edge id="W_out" from="r_w" to="W" priority="1" numLanes="1" speed="13.89"/>
    <edge id="SS_feed" from="SS" to="S" priority="1" numLanes="1" speed="13.89"/>
    <roundabout nodes="r_s r_e r_n r_w" edges="ring_se ring_en ring_nw ring_ws"/>
</edges>
