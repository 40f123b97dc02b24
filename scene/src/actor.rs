//! Road users: oriented boxes, classes, states.

use serde::{Deserialize, Serialize};

use crate::pose::{Point2, Pose2};

/// A box in the bird's-eye view, with a height: centre and heading in the world frame, sizes in metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OrientedBox {
    /// Centre x, metres.
    pub x: f64,
    /// Centre y, metres.
    pub y: f64,
    /// Heading of the length axis, radians counter-clockwise from +x.
    pub heading: f64,
    /// Extent along the heading, metres.
    pub length: f64,
    /// Extent across the heading, metres.
    pub width: f64,
    /// Extent upwards from the ground, metres (0 where unknown, as in detections).
    #[serde(default)]
    pub height: f64,
}

impl OrientedBox {
    /// The box's centre pose.
    pub fn pose(&self) -> Pose2 {
        Pose2::new(self.x, self.y, self.heading)
    }

    /// Corners counter-clockwise, starting front-left: front-left, rear-left, rear-right, front-right.
    pub fn corners(&self) -> [Point2; 4] {
        let (s, c) = self.heading.sin_cos();
        let (hl, hw) = (self.length / 2.0, self.width / 2.0);
        let at = |u: f64, v: f64| [self.x + c * u - s * v, self.y + s * u + c * v];
        [at(hl, hw), at(-hl, hw), at(-hl, -hw), at(hl, -hw)]
    }

    /// Centre of the front edge (where SUMO places a vehicle's position).
    pub fn front_center(&self) -> Point2 {
        let (s, c) = self.heading.sin_cos();
        [self.x + c * self.length / 2.0, self.y + s * self.length / 2.0]
    }
}

/// What kind of road user an actor is (from SUMO's vClass or highway-env's vehicle type).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ActorClass {
    /// Passenger cars, taxis, vans, emergency vehicles.
    Car,
    /// Trucks and trailers.
    Truck,
    /// Buses and coaches.
    Bus,
    /// Motorcycles and mopeds.
    Motorcycle,
    /// Bicycles.
    Bicycle,
    /// Pedestrians.
    Pedestrian,
    /// Anything else.
    Other,
}

impl ActorClass {
    /// Maps a SUMO vehicle class name (`vehicle.getVehicleClass`) to our class.
    pub fn from_sumo_vclass(vclass: &str) -> Self {
        match vclass {
            "passenger" | "private" | "taxi" | "evehicle" | "emergency" | "authority" | "army" | "vip"
            | "delivery" | "custom1" | "custom2" => Self::Car,
            "truck" | "trailer" => Self::Truck,
            "bus" | "coach" => Self::Bus,
            "motorcycle" | "moped" => Self::Motorcycle,
            "bicycle" => Self::Bicycle,
            "pedestrian" => Self::Pedestrian,
            _ => Self::Other,
        }
    }
}

/// One road user at one instant, in the world frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ActorState {
    /// Stable id within a run (SUMO's vehicle id; `hwN` for highway-env vehicles).
    pub id: String,
    /// Road-user class.
    pub class: ActorClass,
    /// Oriented box: centre, heading, length, width, height.
    #[serde(rename = "box")]
    pub bbox: OrientedBox,
    /// Speed along the heading, metres per second.
    pub speed: f64,
}

/// The ego vehicle (where the sensor is mounted): its id, its box's centre pose, speed and size.
/// Serialized with `x`, `y`, `heading` at the top level, as `frames.jsonl` expects.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EgoState {
    /// The ego's id in the simulator.
    pub id: String,
    /// Box centre x, metres.
    pub x: f64,
    /// Box centre y, metres.
    pub y: f64,
    /// Heading, radians counter-clockwise from +x.
    pub heading: f64,
    /// Speed, metres per second.
    pub speed: f64,
    /// Length, metres.
    pub length: f64,
    /// Width, metres.
    pub width: f64,
    /// Height, metres.
    pub height: f64,
}

impl EgoState {
    /// The ego's box centre pose.
    pub fn pose(&self) -> Pose2 {
        Pose2::new(self.x, self.y, self.heading)
    }

    /// The ego's oriented box.
    pub fn bbox(&self) -> OrientedBox {
        OrientedBox { x: self.x, y: self.y, heading: self.heading, length: self.length, width: self.width, height: self.height }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn corners_of_axis_aligned_box() {
        let b = OrientedBox { x: 1.0, y: 1.0, heading: 0.0, length: 4.0, width: 2.0, height: 1.5 };
        assert_eq!(b.corners(), [[3.0, 2.0], [-1.0, 2.0], [-1.0, 0.0], [3.0, 0.0]]);
        assert_eq!(b.front_center(), [3.0, 1.0]);
    }

    #[test]
    fn actor_serializes_box_under_its_contract_name() {
        let a = ActorState {
            id: "veh3".into(),
            class: ActorClass::Car,
            bbox: OrientedBox { x: 1.0, y: 2.0, heading: 0.5, length: 4.5, width: 1.8, height: 1.5 },
            speed: 3.0,
        };
        let json = serde_json::to_string(&a).expect("serializable");
        assert_eq!(
            json,
            r#"{"id":"veh3","class":"car","box":{"x":1.0,"y":2.0,"heading":0.5,"length":4.5,"width":1.8,"height":1.5},"speed":3.0}"#
        );
        let back: ActorState = serde_json::from_str(&json).expect("round trip");
        assert_eq!(back, a);
    }
}
