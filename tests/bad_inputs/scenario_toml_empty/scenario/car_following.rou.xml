<?xml version="1.0" encoding="UTF-8"?>
<!-- car_following: a platoon departing with 1.3 s headways; the lead brakes hard five times
     (three full stops, two slow-downs to walking pace). Oncoming traffic and traffic
     behind the platoon are random (probability) flows. Sorted by depart time. -->
<routes xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/routes_file.xsd">
    <vType id="ego_car" vClass="passenger" length="4.60" width="1.85" height="1.50" minGap="2.50" accel="2.6" decel="4.5" emergencyDecel="9.0" sigma="0.0" speedFactor="1.0" speedDev="0.0" maxSpeed="30.0" color="1,0,0"/>
    <vType id="car" vClass="passenger" length="4.50" width="1.80" height="1.45" minGap="2.50" accel="2.6" decel="4.5" emergencyDecel="9.0" sigma="0.5" speedFactor="normc(1.0,0.1,0.8,1.2)" color="0.8,0.8,0.8"/>
    <vType id="suv" vClass="passenger" length="4.90" width="1.95" height="1.75" minGap="2.50" accel="2.3" decel="4.5" emergencyDecel="9.0" sigma="0.5" speedFactor="normc(1.0,0.1,0.8,1.2)" color="0.2,0.3,0.8"/>
    <vType id="van" vClass="delivery" length="5.80" width="2.05" height="2.40" minGap="2.50" accel="2.0" decel="4.5" emergencyDecel="8.0" sigma="0.5" speedFactor="normc(0.95,0.1,0.8,1.1)" color="1,1,1"/>
    <vType id="truck" vClass="truck" length="12.00" width="2.50" height="3.60" minGap="3.00" accel="1.3" decel="4.0" emergencyDecel="7.0" sigma="0.5" maxSpeed="25.0" speedFactor="normc(0.9,0.05,0.8,1.0)" color="0.6,0.4,0.2"/>
    <vType id="bus" vClass="bus" length="12.00" width="2.55" height="3.20" minGap="3.00" accel="1.2" decel="4.0" emergencyDecel="7.0" sigma="0.5" maxSpeed="22.0" speedFactor="normc(0.9,0.05,0.8,1.0)" color="1,0.8,0"/>
    <vTypeDistribution id="mix" vTypes="car suv van truck bus" probabilities="0.62 0.2 0.08 0.07 0.03"/>
    <vType id="lead_car" vClass="passenger" length="4.50" width="1.80" height="1.45" minGap="2.50" accel="2.6" decel="6.0" emergencyDecel="9.0" sigma="0.0" tau="1.0" speedFactor="1.0" speedDev="0.0" color="0,1,0"/>
    <vType id="platoon_car" vClass="passenger" length="4.50" width="1.80" height="1.45" minGap="2.50" accel="2.6" decel="6.0" emergencyDecel="9.0" sigma="0.3" tau="1.0" speedFactor="1.0" speedDev="0.0" color="0.8,0.8,0.8"/>
    <vType id="platoon_suv" vClass="passenger" length="4.90" width="1.95" height="1.75" minGap="2.50" accel="2.3" decel="6.0" emergencyDecel="9.0" sigma="0.3" tau="1.0" speedFactor="1.0" speedDev="0.0" color="0.2,0.3,0.8"/>
    <vType id="platoon_van" vClass="delivery" length="5.80" width="2.05" height="2.40" minGap="2.50" accel="2.0" decel="6.0" emergencyDecel="8.0" sigma="0.3" tau="1.0" speedFactor="1.0" speedDev="0.0" color="1,1,1"/>

    <route id="r_east" edges="east"/>
    <route id="r_west" edges="west"/>

    <flow id="oncoming" type="mix" begin="0.0" end="3600.0" probability="0.18" route="r_west" departLane="best" departPos="base" departSpeed="max"/>
    <vehicle id="lead" type="lead_car" depart="2.0" departLane="0" departPos="base" departSpeed="max" route="r_east">
        <stop lane="east_0" endPos="700" duration="1.0"/>
        <stop lane="east_0" startPos="1080" endPos="1100" speed="6.0"/>
        <stop lane="east_0" endPos="1500" duration="2.0"/>
        <stop lane="east_0" startPos="1860" endPos="1880" speed="4.0"/>
        <stop lane="east_0" endPos="2250" duration="1.0"/>
    </vehicle>
    <vehicle id="p1" type="platoon_car" depart="3.3" departLane="0" departPos="base" departSpeed="max" route="r_east"/>
    <vehicle id="p2" type="platoon_suv" depart="4.6" departLane="0" departPos="base" departSpeed="max" route="r_east"/>
    <vehicle id="p4" type="platoon_van" depart="8.5" departLane="0" departPos="base" departSpeed="max" route="r_east"/>
    <vehicle id="p5" type="platoon_car" depart="9.8" departLane="0" departPos="base" departSpeed="max" route="r_east"/>
    <vehicle id="p6" type="platoon_suv" depart="11.1" departLane="0" departPos="base" departSpeed="max" route="r_east"/>
    <vehicle id="p7" type="platoon_car" depart="12.4" departLane="0" departPos="base" departSpeed="max" route="r_east"/>
    <vehicle id="p8" type="platoon_car" depart="13.7" departLane="0" departPos="base" departSpeed="max" route="r_east"/>
    <vehicle id="p9" type="platoon_van" depart="15.0" departLane="0" departPos="base" departSpeed="max" route="r_east"/>
    <vehicle id="p10" type="platoon_car" depart="16.3" departLane="0" departPos="base" departSpeed="max" route="r_east"/>
    <vehicle id="p11" type="platoon_suv" depart="17.6" departLane="0" departPos="base" departSpeed="max" route="r_east"/>
    <!-- ego: 4th vehicle of the platoon, inserted at warmup_s into the hole the platoon leaves for it -->
    <vehicle id="ego" type="ego_car" depart="20.0" departLane="0" departPos="336.2" departSpeed="max" route="r_east"/>
    <flow id="behind" type="mix" begin="20.2" end="3600.0" probability="0.15" route="r_east" departLane="best" departPos="base" departSpeed="max"/>
</routes>
