<?xml version="1.0" encoding="UTF-8"?>
<!-- unprotected_left: random (probability) flows, heavy north-south straight traffic that
     permissive left-turners have to gap-accept against. Sorted by depart time. -->
<routes xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/routes_file.xsd">
    <vType id="ego_car" vClass="passenger" length="4.60" width="1.85" height="1.50" minGap="2.50" accel="2.6" decel="4.5" emergencyDecel="9.0" sigma="0.0" speedFactor="1.0" speedDev="0.0" maxSpeed="20.0" color="1,0,0"/>
    <vType id="car" vClass="passenger" length="4.50" width="1.80" height="1.45" minGap="2.50" accel="2.6" decel="4.5" emergencyDecel="9.0" sigma="0.5" speedFactor="normc(1.0,0.1,0.8,1.2)" color="0.8,0.8,0.8"/>
    <vType id="suv" vClass="passenger" length="4.90" width="1.95" height="1.75" minGap="2.50" accel="2.3" decel="4.5" emergencyDecel="9.0" sigma="0.5" speedFactor="normc(1.0,0.1,0.8,1.2)" color="0.2,0.3,0.8"/>
    <vType id="van" vClass="delivery" length="5.80" width="2.05" height="2.40" minGap="2.50" accel="2.0" decel="4.5" emergencyDecel="8.0" sigma="0.5" speedFactor="normc(0.95,0.1,0.8,1.1)" color="1,1,1"/>
    <vType id="truck" vClass="truck" length="12.00" width="2.50" height="3.60" minGap="3.00" accel="1.3" decel="4.0" emergencyDecel="7.0" sigma="0.5" maxSpeed="25.0" speedFactor="normc(0.9,0.05,0.8,1.0)" color="0.6,0.4,0.2"/>
    <vType id="bus" vClass="bus" length="12.00" width="2.55" height="3.20" minGap="3.00" accel="1.2" decel="4.0" emergencyDecel="7.0" sigma="0.5" maxSpeed="22.0" speedFactor="normc(0.9,0.05,0.8,1.0)" color="1,0.8,0"/>
    <vTypeDistribution id="mix" vTypes="car suv van truck bus" probabilities="0.66 0.22 0.07 0.03 0.02"/>

    <flow id="S_left" type="mix" begin="0.0" end="3600.0" probability="0.0556" from="S2C" to="C2W" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="S_straight" type="mix" begin="0.0" end="3600.0" probability="0.1250" from="S2C" to="C2N" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="S_right" type="mix" begin="0.0" end="3600.0" probability="0.0167" from="S2C" to="C2E" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="N_left" type="mix" begin="0.0" end="3600.0" probability="0.0333" from="N2C" to="C2E" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="N_straight" type="mix" begin="0.0" end="3600.0" probability="0.2500" from="N2C" to="C2S" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="N_right" type="mix" begin="0.0" end="3600.0" probability="0.0167" from="N2C" to="C2W" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="E_left" type="mix" begin="0.0" end="3600.0" probability="0.0278" from="E2C" to="C2S" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="E_straight" type="mix" begin="0.0" end="3600.0" probability="0.0611" from="E2C" to="C2W" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="E_right" type="mix" begin="0.0" end="3600.0" probability="0.0111" from="E2C" to="C2N" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="W_left" type="mix" begin="0.0" end="3600.0" probability="0.0278" from="W2C" to="C2N" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="W_straight" type="mix" begin="0.0" end="3600.0" probability="0.0611" from="W2C" to="C2E" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="W_right" type="mix" begin="0.0" end="3600.0" probability="0.0111" from="W2C" to="C2S" departLane="best" departPos="base" departSpeed="max"/>

    <!-- ego: inserted at warmup_s on its own feeder edge, approaches from the south and turns left (permissive) -->
    <vehicle id="ego" type="ego_car" depart="65.0" departLane="best" departPos="base" departSpeed="max">
        <route edges="SS2S S2C C2W"/>
    </vehicle>
</routes>
