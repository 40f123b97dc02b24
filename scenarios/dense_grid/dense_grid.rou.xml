<?xml version="1.0" encoding="UTF-8"?>
<!-- dense_grid: random (probability) flows from each of the 12 fringe entries to every
     fringe exit on another side (~190 veh/h per entry; routes computed by SUMO at
     insertion from the from/to edges). Sorted by depart time. -->
<routes xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/routes_file.xsd">
    <vType id="ego_car" vClass="passenger" length="4.60" width="1.85" height="1.50" minGap="2.50" accel="2.6" decel="4.5" emergencyDecel="9.0" sigma="0.0" speedFactor="1.0" speedDev="0.0" maxSpeed="20.0" color="1,0,0"/>
    <vType id="car" vClass="passenger" length="4.50" width="1.80" height="1.45" minGap="2.50" accel="2.6" decel="4.5" emergencyDecel="9.0" sigma="0.5" speedFactor="normc(1.0,0.1,0.8,1.2)" color="0.8,0.8,0.8"/>
    <vType id="suv" vClass="passenger" length="4.90" width="1.95" height="1.75" minGap="2.50" accel="2.3" decel="4.5" emergencyDecel="9.0" sigma="0.5" speedFactor="normc(1.0,0.1,0.8,1.2)" color="0.2,0.3,0.8"/>
    <vType id="van" vClass="delivery" length="5.80" width="2.05" height="2.40" minGap="2.50" accel="2.0" decel="4.5" emergencyDecel="8.0" sigma="0.5" speedFactor="normc(0.95,0.1,0.8,1.1)" color="1,1,1"/>
    <vType id="box_truck" vClass="truck" length="7.50" width="2.30" height="3.20" minGap="2.50" accel="1.6" decel="4.5" emergencyDecel="8.0" sigma="0.5" maxSpeed="25.0" speedFactor="normc(0.9,0.05,0.8,1.0)" color="0.9,0.5,0.1"/>
    <vTypeDistribution id="mix" vTypes="car suv van box_truck" probabilities="0.66 0.22 0.08 0.04"/>

    <flow id="FS0_to_FN0" type="mix" begin="0.0" end="3600.0" probability="0.00880" from="FS0_J00" to="J02_FN0" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FS0_to_FW0" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FS0_J00" to="J00_FW0" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FS0_to_FE0" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FS0_J00" to="J20_FE0" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FS0_to_FN1" type="mix" begin="0.0" end="3600.0" probability="0.00880" from="FS0_J00" to="J12_FN1" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FS0_to_FW1" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FS0_J00" to="J01_FW1" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FS0_to_FE1" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FS0_J00" to="J21_FE1" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FS0_to_FN2" type="mix" begin="0.0" end="3600.0" probability="0.00880" from="FS0_J00" to="J22_FN2" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FS0_to_FW2" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FS0_J00" to="J02_FW2" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FS0_to_FE2" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FS0_J00" to="J22_FE2" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FN0_to_FS0" type="mix" begin="0.0" end="3600.0" probability="0.00880" from="FN0_J02" to="J00_FS0" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FN0_to_FW0" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FN0_J02" to="J00_FW0" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FN0_to_FE0" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FN0_J02" to="J20_FE0" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FN0_to_FS1" type="mix" begin="0.0" end="3600.0" probability="0.00880" from="FN0_J02" to="J10_FS1" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FN0_to_FW1" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FN0_J02" to="J01_FW1" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FN0_to_FE1" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FN0_J02" to="J21_FE1" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FN0_to_FS2" type="mix" begin="0.0" end="3600.0" probability="0.00880" from="FN0_J02" to="J20_FS2" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FN0_to_FW2" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FN0_J02" to="J02_FW2" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FN0_to_FE2" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FN0_J02" to="J22_FE2" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FW0_to_FS0" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FW0_J00" to="J00_FS0" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FW0_to_FN0" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FW0_J00" to="J02_FN0" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FW0_to_FE0" type="mix" begin="0.0" end="3600.0" probability="0.00880" from="FW0_J00" to="J20_FE0" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FW0_to_FS1" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FW0_J00" to="J10_FS1" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FW0_to_FN1" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FW0_J00" to="J12_FN1" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FW0_to_FE1" type="mix" begin="0.0" end="3600.0" probability="0.00880" from="FW0_J00" to="J21_FE1" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FW0_to_FS2" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FW0_J00" to="J20_FS2" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FW0_to_FN2" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FW0_J00" to="J22_FN2" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FW0_to_FE2" type="mix" begin="0.0" end="3600.0" probability="0.00880" from="FW0_J00" to="J22_FE2" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FE0_to_FS0" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FE0_J20" to="J00_FS0" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FE0_to_FN0" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FE0_J20" to="J02_FN0" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FE0_to_FW0" type="mix" begin="0.0" end="3600.0" probability="0.00880" from="FE0_J20" to="J00_FW0" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FE0_to_FS1" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FE0_J20" to="J10_FS1" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FE0_to_FN1" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FE0_J20" to="J12_FN1" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FE0_to_FW1" type="mix" begin="0.0" end="3600.0" probability="0.00880" from="FE0_J20" to="J01_FW1" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FE0_to_FS2" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FE0_J20" to="J20_FS2" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FE0_to_FN2" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FE0_J20" to="J22_FN2" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FE0_to_FW2" type="mix" begin="0.0" end="3600.0" probability="0.00880" from="FE0_J20" to="J02_FW2" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FS1_to_FN0" type="mix" begin="0.0" end="3600.0" probability="0.00880" from="FS1_J10" to="J02_FN0" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FS1_to_FW0" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FS1_J10" to="J00_FW0" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FS1_to_FE0" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FS1_J10" to="J20_FE0" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FS1_to_FN1" type="mix" begin="0.0" end="3600.0" probability="0.00880" from="FS1_J10" to="J12_FN1" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FS1_to_FW1" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FS1_J10" to="J01_FW1" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FS1_to_FE1" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FS1_J10" to="J21_FE1" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FS1_to_FN2" type="mix" begin="0.0" end="3600.0" probability="0.00880" from="FS1_J10" to="J22_FN2" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FS1_to_FW2" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FS1_J10" to="J02_FW2" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FS1_to_FE2" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FS1_J10" to="J22_FE2" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FN1_to_FS0" type="mix" begin="0.0" end="3600.0" probability="0.00880" from="FN1_J12" to="J00_FS0" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FN1_to_FW0" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FN1_J12" to="J00_FW0" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FN1_to_FE0" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FN1_J12" to="J20_FE0" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FN1_to_FS1" type="mix" begin="0.0" end="3600.0" probability="0.00880" from="FN1_J12" to="J10_FS1" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FN1_to_FW1" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FN1_J12" to="J01_FW1" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FN1_to_FE1" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FN1_J12" to="J21_FE1" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FN1_to_FS2" type="mix" begin="0.0" end="3600.0" probability="0.00880" from="FN1_J12" to="J20_FS2" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FN1_to_FW2" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FN1_J12" to="J02_FW2" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FN1_to_FE2" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FN1_J12" to="J22_FE2" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FW1_to_FS0" type="mix" begin="0.0" end="3600.0" probability="0.00110" from="FW1_J01" to="J00_FS0" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FW1_to_FN0" type="mix" begin="0.0" end="3600.0" probability="0.00110" from="FW1_J01" to="J02_FN0" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FW1_to_FE0" type="mix" begin="0.0" end="3600.0" probability="0.00220" from="FW1_J01" to="J20_FE0" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FW1_to_FS1" type="mix" begin="0.0" end="3600.0" probability="0.00110" from="FW1_J01" to="J10_FS1" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FW1_to_FN1" type="mix" begin="0.0" end="3600.0" probability="0.00110" from="FW1_J01" to="J12_FN1" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FW1_to_FE1" type="mix" begin="0.0" end="3600.0" probability="0.00220" from="FW1_J01" to="J21_FE1" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FW1_to_FS2" type="mix" begin="0.0" end="3600.0" probability="0.00110" from="FW1_J01" to="J20_FS2" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FW1_to_FN2" type="mix" begin="0.0" end="3600.0" probability="0.00110" from="FW1_J01" to="J22_FN2" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FW1_to_FE2" type="mix" begin="0.0" end="3600.0" probability="0.00220" from="FW1_J01" to="J22_FE2" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FE1_to_FS0" type="mix" begin="0.0" end="3600.0" probability="0.00110" from="FE1_J21" to="J00_FS0" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FE1_to_FN0" type="mix" begin="0.0" end="3600.0" probability="0.00110" from="FE1_J21" to="J02_FN0" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FE1_to_FW0" type="mix" begin="0.0" end="3600.0" probability="0.00220" from="FE1_J21" to="J00_FW0" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FE1_to_FS1" type="mix" begin="0.0" end="3600.0" probability="0.00110" from="FE1_J21" to="J10_FS1" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FE1_to_FN1" type="mix" begin="0.0" end="3600.0" probability="0.00110" from="FE1_J21" to="J12_FN1" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FE1_to_FW1" type="mix" begin="0.0" end="3600.0" probability="0.00220" from="FE1_J21" to="J01_FW1" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FE1_to_FS2" type="mix" begin="0.0" end="3600.0" probability="0.00110" from="FE1_J21" to="J20_FS2" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FE1_to_FN2" type="mix" begin="0.0" end="3600.0" probability="0.00110" from="FE1_J21" to="J22_FN2" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FE1_to_FW2" type="mix" begin="0.0" end="3600.0" probability="0.00220" from="FE1_J21" to="J02_FW2" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FS2_to_FN0" type="mix" begin="0.0" end="3600.0" probability="0.00880" from="FS2_J20" to="J02_FN0" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FS2_to_FW0" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FS2_J20" to="J00_FW0" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FS2_to_FE0" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FS2_J20" to="J20_FE0" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FS2_to_FN1" type="mix" begin="0.0" end="3600.0" probability="0.00880" from="FS2_J20" to="J12_FN1" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FS2_to_FW1" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FS2_J20" to="J01_FW1" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FS2_to_FE1" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FS2_J20" to="J21_FE1" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FS2_to_FN2" type="mix" begin="0.0" end="3600.0" probability="0.00880" from="FS2_J20" to="J22_FN2" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FS2_to_FW2" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FS2_J20" to="J02_FW2" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FS2_to_FE2" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FS2_J20" to="J22_FE2" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FN2_to_FS0" type="mix" begin="0.0" end="3600.0" probability="0.00880" from="FN2_J22" to="J00_FS0" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FN2_to_FW0" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FN2_J22" to="J00_FW0" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FN2_to_FE0" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FN2_J22" to="J20_FE0" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FN2_to_FS1" type="mix" begin="0.0" end="3600.0" probability="0.00880" from="FN2_J22" to="J10_FS1" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FN2_to_FW1" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FN2_J22" to="J01_FW1" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FN2_to_FE1" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FN2_J22" to="J21_FE1" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FN2_to_FS2" type="mix" begin="0.0" end="3600.0" probability="0.00880" from="FN2_J22" to="J20_FS2" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FN2_to_FW2" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FN2_J22" to="J02_FW2" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FN2_to_FE2" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FN2_J22" to="J22_FE2" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FW2_to_FS0" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FW2_J02" to="J00_FS0" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FW2_to_FN0" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FW2_J02" to="J02_FN0" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FW2_to_FE0" type="mix" begin="0.0" end="3600.0" probability="0.00880" from="FW2_J02" to="J20_FE0" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FW2_to_FS1" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FW2_J02" to="J10_FS1" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FW2_to_FN1" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FW2_J02" to="J12_FN1" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FW2_to_FE1" type="mix" begin="0.0" end="3600.0" probability="0.00880" from="FW2_J02" to="J21_FE1" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FW2_to_FS2" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FW2_J02" to="J20_FS2" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FW2_to_FN2" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FW2_J02" to="J22_FN2" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FW2_to_FE2" type="mix" begin="0.0" end="3600.0" probability="0.00880" from="FW2_J02" to="J22_FE2" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FE2_to_FS0" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FE2_J22" to="J00_FS0" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FE2_to_FN0" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FE2_J22" to="J02_FN0" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FE2_to_FW0" type="mix" begin="0.0" end="3600.0" probability="0.00880" from="FE2_J22" to="J00_FW0" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FE2_to_FS1" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FE2_J22" to="J10_FS1" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FE2_to_FN1" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FE2_J22" to="J12_FN1" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FE2_to_FW1" type="mix" begin="0.0" end="3600.0" probability="0.00880" from="FE2_J22" to="J01_FW1" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FE2_to_FS2" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FE2_J22" to="J20_FS2" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FE2_to_FN2" type="mix" begin="0.0" end="3600.0" probability="0.00440" from="FE2_J22" to="J22_FN2" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="FE2_to_FW2" type="mix" begin="0.0" end="3600.0" probability="0.00880" from="FE2_J22" to="J02_FW2" departLane="best" departPos="base" departSpeed="max"/>

    <!-- ego: inserted at warmup_s on its own feeder south of J10; crosses the grid northwards on the arterial through
         J10 (major road, cross traffic has stop signs), J11 (traffic light) and J12 (major road, stop signs) -->
    <vehicle id="ego" type="ego_car" depart="120.0" departLane="best" departPos="base" departSpeed="max">
        <route edges="FS1F_FS1 FS1_J10 J10_J11 J11_J12 J12_FN1"/>
    </vehicle>
</routes>
