//! An Interacting Multiple Model filter of two unscented Kalman filters over the state
//! `[x, y, heading, speed, yaw rate]` (world frame, metres, radians, m/s, rad/s), measured as `[x, y, heading]`:
//! a constant-velocity model (straight line, the yaw rate unused) and a constant-turn-rate-and-velocity model.

use nalgebra::{SMatrix, SVector};

/// State.
pub type State = SVector<f64, 5>;
/// State covariance.
pub type Cov = SMatrix<f64, 5, 5>;
/// Measurement `[x, y, heading]`.
pub type Meas = SVector<f64, 3>;
type MeasCov = SMatrix<f64, 3, 3>;

/// Wraps an angle to (-pi, pi].
pub fn wrap(a: f64) -> f64 {
    let t = a.rem_euclid(std::f64::consts::TAU);
    if t > std::f64::consts::PI { t - std::f64::consts::TAU } else { t }
}

/// A motion model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Motion {
    /// Straight at constant speed.
    ConstantVelocity,
    /// Constant speed and turn rate.
    ConstantTurnRate,
}

/// Noise of the filters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Noise {
    /// Longitudinal acceleration noise, m/s^2 (constant velocity, constant turn rate).
    pub accel: [f64; 2],
    /// Yaw acceleration noise, rad/s^2 (constant velocity, constant turn rate).
    pub yaw_accel: [f64; 2],
    /// Measurement standard deviations: position (m), heading (rad).
    pub meas_pos_m: f64,
    /// Heading measurement standard deviation, rad.
    pub meas_heading_rad: f64,
    /// Probability of staying in a model per step.
    pub stay: f64,
}

impl Default for Noise {
    fn default() -> Self {
        Self { accel: [2.0, 1.5], yaw_accel: [0.05, 0.8], meas_pos_m: 0.3, meas_heading_rad: 0.1, stay: 0.95 }
    }
}

/// One step of a motion model.
pub fn propagate(motion: Motion, s: &State, dt: f64) -> State {
    let (x, y, h, v, w) = (s[0], s[1], s[2], s[3], s[4]);
    match motion {
        Motion::ConstantVelocity => State::new(x + v * h.cos() * dt, y + v * h.sin() * dt, h, v, w),
        Motion::ConstantTurnRate if w.abs() > 1e-4 => {
            let h1 = h + w * dt;
            State::new(x + v / w * (h1.sin() - h.sin()), y + v / w * (h.cos() - h1.cos()), wrap(h1), v, w)
        }
        Motion::ConstantTurnRate => State::new(x + v * h.cos() * dt, y + v * h.sin() * dt, wrap(h + w * dt), v, w),
    }
}

fn process_noise(motion: Motion, s: &State, dt: f64, n: &Noise) -> Cov {
    let k = if motion == Motion::ConstantVelocity { 0 } else { 1 };
    let (sa, sw) = (n.accel[k], n.yaw_accel[k]);
    let (c, si) = (s[2].cos(), s[2].sin());
    // Discrete white-acceleration noise along the heading and on the yaw rate.
    let g_a = SVector::<f64, 5>::new(0.5 * dt * dt * c, 0.5 * dt * dt * si, 0.0, dt, 0.0);
    let g_w = SVector::<f64, 5>::new(0.0, 0.0, 0.5 * dt * dt, 0.0, dt);
    let mut q = g_a * g_a.transpose() * (sa * sa) + g_w * g_w.transpose() * (sw * sw);
    // A floor on the position noise keeps the covariance positive definite across the lateral axis.
    q[(0, 0)] += 1e-4;
    q[(1, 1)] += 1e-4;
    q
}

/// Unscented transform weights for n = 5, kappa = 1 (all positive): the centre 1/6, the others 1/12.
const LAMBDA: f64 = 1.0;
const W0: f64 = LAMBDA / (5.0 + LAMBDA);
const WI: f64 = 1.0 / (2.0 * (5.0 + LAMBDA));

fn sigma_points(x: &State, p: &Cov) -> [State; 11] {
    let scaled = p * (5.0 + LAMBDA);
    let l = nalgebra::Cholesky::new(scaled).map(|c| c.l()).unwrap_or_else(|| {
        // Not positive definite (round-off): fall back to the square roots of the diagonal.
        Cov::from_diagonal(&scaled.diagonal().map(|d| d.max(1e-9).sqrt()))
    });
    let mut pts = [*x; 11];
    for i in 0..5 {
        let col = l.column(i).into_owned();
        pts[1 + i] = x + col;
        pts[6 + i] = x - col;
    }
    pts
}

fn mean_state(pts: &[State; 11]) -> State {
    let w = |i: usize| if i == 0 { W0 } else { WI };
    let mut m = State::zeros();
    let (mut s, mut c) = (0.0, 0.0);
    for (i, p) in pts.iter().enumerate() {
        m += p * w(i);
        s += w(i) * p[2].sin();
        c += w(i) * p[2].cos();
    }
    m[2] = s.atan2(c);
    m
}

fn state_diff(a: &State, b: &State) -> State {
    let mut d = a - b;
    d[2] = wrap(d[2]);
    d
}

fn meas_of(s: &State) -> Meas {
    Meas::new(s[0], s[1], s[2])
}

fn meas_diff(a: &Meas, b: &Meas) -> Meas {
    let mut d = a - b;
    d[2] = wrap(d[2]);
    d
}

/// One unscented Kalman filter's estimate.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    /// Mean.
    pub x: State,
    /// Covariance.
    pub p: Cov,
}

impl Estimate {
    /// The unscented prediction through `motion` over `dt` seconds.
    pub fn predict(&self, motion: Motion, dt: f64, noise: &Noise) -> Estimate {
        let pts = sigma_points(&self.x, &self.p).map(|s| propagate(motion, &s, dt));
        let x = mean_state(&pts);
        let mut p = process_noise(motion, &x, dt, noise);
        for (i, s) in pts.iter().enumerate() {
            let d = state_diff(s, &x);
            p += d * d.transpose() * if i == 0 { W0 } else { WI };
        }
        Estimate { x, p: (p + p.transpose()) * 0.5 }
    }

    /// The update with measurement `z`; returns the updated estimate and the measurement's likelihood.
    pub fn update(&self, z: &Meas, noise: &Noise) -> (Estimate, f64) {
        let pts = sigma_points(&self.x, &self.p);
        let zs = pts.map(|s| meas_of(&s));
        let w = |i: usize| if i == 0 { W0 } else { WI };
        let mut zm = Meas::zeros();
        let (mut sn, mut cs) = (0.0, 0.0);
        for (i, z) in zs.iter().enumerate() {
            zm += z * w(i);
            sn += w(i) * z[2].sin();
            cs += w(i) * z[2].cos();
        }
        zm[2] = sn.atan2(cs);
        let r = MeasCov::from_diagonal(&Meas::new(noise.meas_pos_m.powi(2), noise.meas_pos_m.powi(2), noise.meas_heading_rad.powi(2)));
        let mut s = r;
        let mut pxz = SMatrix::<f64, 5, 3>::zeros();
        for i in 0..11 {
            let dz = meas_diff(&zs[i], &zm);
            s += dz * dz.transpose() * w(i);
            pxz += state_diff(&pts[i], &self.x) * dz.transpose() * w(i);
        }
        let Some(s_inv) = s.try_inverse() else { return (self.clone(), 0.0) };
        let k = pxz * s_inv;
        let nu = meas_diff(z, &zm);
        let mut x = self.x + k * nu;
        x[2] = wrap(x[2]);
        let p = self.p - k * s * k.transpose();
        let det = s.determinant().max(1e-300);
        let md = (nu.transpose() * s_inv * nu)[(0, 0)];
        let like = (-0.5 * md).exp() / ((2.0 * std::f64::consts::PI).powi(3) * det).sqrt();
        (Estimate { x, p: (p + p.transpose()) * 0.5 }, like)
    }
}

/// The two-model IMM.
#[derive(Debug, Clone, PartialEq)]
pub struct Imm {
    /// Per-model estimates: constant velocity, constant turn rate.
    pub models: [Estimate; 2],
    /// Model probabilities.
    pub mu: [f64; 2],
}

const MOTIONS: [Motion; 2] = [Motion::ConstantVelocity, Motion::ConstantTurnRate];

impl Imm {
    /// Starts at a measurement with unknown speed (`speed_sigma` m/s around `speed`) and yaw rate.
    pub fn new(z: &Meas, speed: f64, speed_sigma: f64, noise: &Noise) -> Self {
        let x = State::new(z[0], z[1], z[2], speed, 0.0);
        let p = Cov::from_diagonal(&State::new(noise.meas_pos_m.powi(2), noise.meas_pos_m.powi(2), noise.meas_heading_rad.powi(2), speed_sigma.powi(2), 0.3f64.powi(2)));
        let e = Estimate { x, p };
        Self { models: [e.clone(), e], mu: [0.5, 0.5] }
    }

    /// The combined estimate.
    pub fn combined(&self) -> Estimate {
        combine(&self.models, &self.mu)
    }

    /// Mixes and predicts each model `dt` ahead; the model probabilities become the predicted ones.
    pub fn predict(&mut self, dt: f64, noise: &Noise) {
        let pi = [[noise.stay, 1.0 - noise.stay], [1.0 - noise.stay, noise.stay]];
        let c: [f64; 2] = std::array::from_fn(|j| (0..2).map(|i| pi[i][j] * self.mu[i]).sum::<f64>().max(1e-300));
        let mixed: [Estimate; 2] = std::array::from_fn(|j| {
            let w: [f64; 2] = std::array::from_fn(|i| pi[i][j] * self.mu[i] / c[j]);
            combine(&self.models, &w)
        });
        self.models = std::array::from_fn(|j| mixed[j].predict(MOTIONS[j], dt, noise));
        self.mu = c;
    }

    /// Updates the (predicted) models with a measurement, and their probabilities by its likelihoods.
    pub fn update(&mut self, z: &Meas, noise: &Noise) {
        let upd: [(Estimate, f64); 2] = std::array::from_fn(|j| self.models[j].update(z, noise));
        let total: f64 = (0..2).map(|j| upd[j].1 * self.mu[j]).sum();
        if total > 1e-300 {
            self.mu = std::array::from_fn(|j| upd[j].1 * self.mu[j] / total);
        }
        let [(a, _), (b, _)] = upd;
        self.models = [a, b];
    }

    /// One cycle: [`Imm::predict`], then [`Imm::update`] when there is a measurement.
    pub fn step(&mut self, dt: f64, z: Option<&Meas>, noise: &Noise) {
        self.predict(dt, noise);
        if let Some(z) = z {
            self.update(z, noise);
        }
    }
}

/// The moment-matched combination of estimates with weights `w` (headings averaged on the circle).
fn combine(models: &[Estimate; 2], w: &[f64; 2]) -> Estimate {
    let mut x = models[0].x * w[0] + models[1].x * w[1];
    x[2] = (w[0] * models[0].x[2].sin() + w[1] * models[1].x[2].sin()).atan2(w[0] * models[0].x[2].cos() + w[1] * models[1].x[2].cos());
    let mut p = Cov::zeros();
    for k in 0..2 {
        let d = state_diff(&models[k].x, &x);
        p += (models[k].p + d * d.transpose()) * w[k];
    }
    Estimate { x, p }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn propagation_in_closed_form() {
        let s = State::new(0.0, 0.0, 0.0, 10.0, 0.0);
        let a = propagate(Motion::ConstantVelocity, &s, 1.0);
        assert!((a[0] - 10.0).abs() < 1e-12 && a[1].abs() < 1e-12);
        // A quarter circle of radius 10 in pi/2 / w seconds.
        let w = 0.5;
        let s = State::new(0.0, 0.0, 0.0, 10.0 * w, w);
        let t = std::f64::consts::FRAC_PI_2 / w;
        let b = propagate(Motion::ConstantTurnRate, &s, t);
        assert!((b[0] - 10.0).abs() < 1e-9 && (b[1] - 10.0).abs() < 1e-9 && (b[2] - std::f64::consts::FRAC_PI_2).abs() < 1e-9, "{b}");
    }

    /// Measurements of a car: straight, or turning at 0.3 rad/s, at 10 m/s.
    fn run(turn: f64) -> Imm {
        let noise = Noise::default();
        let mut truth = State::new(0.0, 0.0, 0.3, 10.0, turn);
        let mut imm = Imm::new(&meas_of(&truth), 8.0, 5.0, &noise);
        for _ in 0..40 {
            truth = propagate(Motion::ConstantTurnRate, &truth, 0.1);
            imm.step(0.1, Some(&meas_of(&truth)), &noise);
        }
        let e = imm.combined();
        assert!((e.x[0] - truth[0]).abs() < 0.3 && (e.x[1] - truth[1]).abs() < 0.3, "position {e:?} vs {truth}");
        assert!((e.x[3] - 10.0).abs() < 0.5, "speed {}", e.x[3]);
        assert!((e.x[4] - turn).abs() < 0.05, "yaw rate {} vs {turn}", e.x[4]);
        imm
    }

    #[test]
    fn the_imm_learns_speed_and_turn_rate_and_picks_the_right_model() {
        let straight = run(0.0);
        assert!(straight.mu[0] > 0.6, "straight: P(constant velocity) {:?}", straight.mu);
        let turning = run(0.3);
        assert!(turning.mu[1] > 0.75, "turning: P(constant turn rate) {:?}", turning.mu);
    }

    #[test]
    fn coasting_grows_the_uncertainty() {
        let noise = Noise::default();
        let mut imm = run(0.0);
        let p0 = imm.combined().p;
        for _ in 0..5 {
            imm.step(0.1, None, &noise);
        }
        let p5 = imm.combined().p;
        assert!(p5[(0, 0)] > p0[(0, 0)] && p5[(3, 3)] > p0[(3, 3)], "{p0} -> {p5}");
    }
}
