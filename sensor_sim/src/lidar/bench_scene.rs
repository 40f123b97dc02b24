//! The benchmark scene of the NOTES' ray-casting figures: ground, 50 cars on two crossing four-lane roads
//! around the ego, and 6 buildings beside the roads.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use scene::{ActorClass, ActorState, EgoState, OrientedBox, SceneFrame};

/// Lane centres across a road, metres from its axis; traffic keeps right (negative offsets go forward).
const LANES_M: [f64; 4] = [-5.25, -1.75, 1.75, 5.25];
/// x of the north-south road's axis, metres.
const CROSS_ROAD_X_M: f64 = 40.0;

/// A seeded scene for benchmarks: the ego at the origin heading +x at 10 m/s on an east-west road, 50 cars
/// (ids `car00` ... `car49`, 3.8-5.2 m long, 0-15 m/s along their lanes) on that road and a crossing one at
/// x = 40 m, none overlapping another or the ego, and 6 buildings (8-25 m tall) off the roads.
pub fn bench_scene(seed: u64) -> (SceneFrame, Vec<OrientedBox>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let ego =
        EgoState { id: "ego".into(), x: 0.0, y: 0.0, heading: 0.0, speed: 10.0, length: 4.6, width: 1.9, height: 1.6 };
    let mut actors: Vec<ActorState> = Vec::with_capacity(50);
    let mut taken: Vec<[f64; 2]> = vec![[ego.x, ego.y]];
    while actors.len() < 50 {
        let lane = LANES_M[rng.random_range(0..LANES_M.len())];
        let forward = lane < 0.0;
        let (x, y, heading) = if rng.random_bool(0.7) {
            let along = rng.random_range(-80.0..80.0);
            (along, lane, if forward { 0.0 } else { std::f64::consts::PI })
        } else {
            let along = rng.random_range(-60.0..60.0);
            (
                CROSS_ROAD_X_M - lane,
                along,
                if forward { std::f64::consts::FRAC_PI_2 } else { -std::f64::consts::FRAC_PI_2 },
            )
        };
        // centres 6 m apart never overlap for cars up to 5.2 m long; the ego gets 8 m
        let clear = taken.iter().enumerate().all(|(k, p)| {
            let gap = if k == 0 { 8.0 } else { 6.0 };
            (p[0] - x).hypot(p[1] - y) > gap
        });
        if !clear {
            continue;
        }
        taken.push([x, y]);
        let bbox = OrientedBox {
            x,
            y,
            heading: heading + rng.random_range(-0.05..0.05),
            length: rng.random_range(3.8..5.2),
            width: rng.random_range(1.7..2.0),
            height: rng.random_range(1.4..1.8),
        };
        let id = format!("car{:02}", actors.len());
        actors.push(ActorState { id, class: ActorClass::Car, bbox, speed: rng.random_range(0.0..15.0) });
    }
    let statics = [(10.0, 20.0), (10.0, -20.0), (-30.0, 21.0), (-30.0, -21.0), (70.0, 20.0), (70.0, -22.0)]
        .into_iter()
        .map(|(x, y)| OrientedBox {
            x,
            y,
            heading: 0.0,
            length: rng.random_range(15.0..22.0),
            width: rng.random_range(8.0..12.0),
            height: rng.random_range(8.0..25.0),
        })
        .collect();
    let frame = SceneFrame { frame: 0, t: 10.0, ego, actors, signals: Vec::new() };
    (frame, statics)
}
