<?xml version="1.0" encoding="UTF-8"?>
<!-- roundabout: random (probability) flows from every arm to every other arm
     (~420 veh/h per arm). Sorted by depart time. -->
<routes xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/routes_file.xsd">
    <vType id="ego_car" vClass="passenger" length="4.60" width="1.85" height="1.50" minGap="2.50" accel="2.6" decel="4.5" emergencyDecel="9.0" sigma="0.0" speedFactor="1.0" speedDev="0.0" maxSpeed="20.0" color="1,0,0"/>
    <vType id="car" vClass="passenger" length="4.50" width="1.80" height="1.45" minGap="2.50" accel="2.6" decel="4.5" emergencyDecel="9.0" sigma="0.5" speedFactor="normc(1.0,0.1,0.8,1.2)" color="0.8,0.8,0.8"/>
    <vType id="suv" vClass="passenger" length="4.90" width="1.95" height="1.75" minGap="2.50" accel="2.3" decel="4.5" emergencyDecel="9.0" sigma="0.5" speedFactor="normc(1.0,0.1,0.8,1.2)" color="0.2,0.3,0.8"/>
    <vType id="van" vClass="delivery" length="5.80" width="2.05" height="2.40" minGap="2.50" accel="2.0" decel="4.5" emergencyDecel="8.0" sigma="0.5" speedFactor="normc(0.95,0.1,0.8,1.1)" color="1,1,1"/>
    <vType id="truck" vClass="truck" length="12.00" width="2.50" height="3.60" minGap="3.00" accel="1.3" decel="4.0" emergencyDecel="7.0" sigma="0.5" maxSpeed="25.0" speedFactor="normc(0.9,0.05,0.8,1.0)" color="0.6,0.4,0.2"/>
    <vType id="bus" vClass="bus" length="12.00" width="2.55" height="3.20" minGap="3.00" accel="1.2" decel="4.0" emergencyDecel="7.0" sigma="0.5" maxSpeed="22.0" speedFactor="normc(0.9,0.05,0.8,1.0)" color="1,0.8,0"/>
    <vTypeDistribution id="mix" vTypes="car suv van truck bus" probabilities="0.66 0.22 0.07 0.03 0.02"/>

    <flow id="S_to_E" type="mix" begin="0.0" end="3600.0" probability="0.0350" from="S_in" to="E_out" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="S_to_N" type="mix" begin="0.0" end="3600.0" probability="0.0525" from="S_in" to="N_out" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="S_to_W" type="mix" begin="0.0" end="3600.0" probability="0.0292" from="S_in" to="W_out" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="E_to_N" type="mix" begin="0.0" end="3600.0" probability="0.0350" from="E_in" to="N_out" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="E_to_W" type="mix" begin="0.0" end="3600.0" probability="0.0525" from="E_in" to="W_out" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="E_to_S" type="mix" begin="0.0" end="3600.0" probability="0.0292" from="E_in" to="S_out" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="N_to_W" type="mix" begin="0.0" end="3600.0" probability="0.0350" from="N_in" to="W_out" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="N_to_S" type="mix" begin="0.0" end="3600.0" probability="0.0525" from="N_in" to="S_out" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="N_to_E" type="mix" begin="0.0" end="3600.0" probability="0.0292" from="N_in" to="E_out" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="W_to_S" type="mix" begin="0.0" end="3600.0" probability="0.0350" from="W_in" to="S_out" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="W_to_E" type="mix" begin="0.0" end="3600.0" probability="0.0525" from="W_in" to="E_out" departLane="best" departPos="base" departSpeed="max"/>
    <flow id="W_to_N" type="mix" begin="0.0" end="3600.0" probability="0.0292" from="W_in" to="N_out" departLane="best" departPos="base" departSpeed="max"/>

    <!-- ego: inserted at warmup_s on its own feeder, enters from the south and leaves at the west arm (third exit) -->
    <vehicle id="ego" type="ego_car" depart="40.0" departLane="best" departPos="base" departSpeed="max">
        <route edges="SS_feed S_in ring_se ring_en ring_nw W_out"/>
    </vehicle>
</routes>
