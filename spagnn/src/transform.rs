//! T_uv: moving an actor's probabilistic output state from its own actor frame into another actor's frame.
//!
//! An output state has, per future step, [`STATE_DIM`] = 7 values in the actor frame (origin at the box centre,
//! x along the heading, y to the left): `mu_x, mu_y, sigma_x, sigma_y, rho, eta, kappa` (bivariate Gaussian of
//! the centre, Von Mises of the heading with mean `eta` and concentration `kappa`).
//!
//! Boxes are `(x_m, y_m, heading_rad)` in one common frame (the BEV / world frame). With `d = theta_u - theta_v`
//! and `R(a)` the rotation by `a`, a point `p` of u's frame is `R(d) p + R(-theta_v) (c_u - c_v)` in v's frame;
//! the covariance becomes `R(d) S R(d)^T` (read back as `sigma_x, sigma_y, rho`), the Von Mises mean
//! `eta + d` (wrapped to `(-pi, pi]` with `atan2`), `kappa` is unchanged.

use burn::tensor::Tensor;

/// Values per future step of an output state: `mu_x, mu_y, sigma_x, sigma_y, rho, eta, kappa`.
pub const STATE_DIM: usize = 7;

/// Smallest variance passed to `sqrt` (keeps the gradient finite for degenerate covariances).
const MIN_VARIANCE: f32 = 1e-12;

/// Moves each state from the frame of box `from` into the frame of box `to`, element-wise over `m`.
///
/// # Shapes
/// - `states`: `[m, steps, 7]`, in the actor frame of `from`.
/// - `from`, `to`: `[m, 3]`, `(x_m, y_m, heading_rad)` in the common frame.
/// - returns `[m, steps, 7]`, in the actor frame of `to`.
pub fn transform_states(states: Tensor<3>, from: Tensor<2>, to: Tensor<2>) -> Tensor<3> {
    let dx = (from.clone().narrow(1, 0, 1) - to.clone().narrow(1, 0, 1)).unsqueeze_dim::<3>(2); // [m, 1, 1]
    let dy = (from.clone().narrow(1, 1, 1) - to.clone().narrow(1, 1, 1)).unsqueeze_dim::<3>(2); // [m, 1, 1]
    let to_heading = to.narrow(1, 2, 1).unsqueeze_dim::<3>(2); // [m, 1, 1]
    let d = from.narrow(1, 2, 1).unsqueeze_dim::<3>(2) - to_heading.clone(); // [m, 1, 1]
    let (ct, st) = (to_heading.clone().cos(), to_heading.sin()); // [m, 1, 1]
    let ox = ct.clone() * dx.clone() + st.clone() * dy.clone(); // [m, 1, 1]
    let oy = ct * dy - st * dx; // [m, 1, 1]
    let (c, s) = (d.clone().cos(), d.clone().sin()); // [m, 1, 1]
    let mu_x = states.clone().narrow(2, 0, 1); // [m, steps, 1]
    let mu_y = states.clone().narrow(2, 1, 1); // [m, steps, 1]
    let sigma_x = states.clone().narrow(2, 2, 1); // [m, steps, 1]
    let sigma_y = states.clone().narrow(2, 3, 1); // [m, steps, 1]
    let rho = states.clone().narrow(2, 4, 1); // [m, steps, 1]
    let eta = states.clone().narrow(2, 5, 1); // [m, steps, 1]
    let kappa = states.narrow(2, 6, 1); // [m, steps, 1]
    let new_mu_x = c.clone() * mu_x.clone() - s.clone() * mu_y.clone() + ox; // [m, steps, 1]
    let new_mu_y = s.clone() * mu_x + c.clone() * mu_y + oy; // [m, steps, 1]
    let a = sigma_x.clone().square(); // [m, steps, 1]
    let b = rho * sigma_x * sigma_y.clone(); // [m, steps, 1]
    let e = sigma_y.square(); // [m, steps, 1]
    let cc = c.clone().square(); // [m, 1, 1]
    let ss = s.clone().square(); // [m, 1, 1]
    let cs = c * s; // [m, 1, 1]
    let var_x = cc.clone() * a.clone() + ss.clone() * e.clone() - cs.clone() * b.clone() * 2.0; // [m, steps, 1]
    let var_y = ss.clone() * a.clone() + cc.clone() * e.clone() + cs.clone() * b.clone() * 2.0; // [m, steps, 1]
    let cov_xy = cs * (a - e) + (cc - ss) * b; // [m, steps, 1]
    let new_sigma_x = var_x.clamp_min(MIN_VARIANCE).sqrt(); // [m, steps, 1]
    let new_sigma_y = var_y.clamp_min(MIN_VARIANCE).sqrt(); // [m, steps, 1]
    let new_rho = cov_xy / (new_sigma_x.clone() * new_sigma_y.clone()); // [m, steps, 1]
    let shifted = eta + d; // [m, steps, 1]
    let new_eta = shifted.clone().sin().atan2(shifted.cos()); // [m, steps, 1]
    Tensor::cat(
        vec![
            new_mu_x,
            new_mu_y,
            new_sigma_x,
            new_sigma_y,
            new_rho,
            new_eta,
            kappa,
        ],
        2,
    ) // [m, steps, 7]
}

/// T_uv over all ordered pairs: element `[u, v]` is actor u's state in actor v's frame (`[u, u]` is u's own).
///
/// # Shapes
/// - `states`: `[n, steps, 7]`, each actor's state in its own frame.
/// - `boxes`: `[n, 3]`, `(x_m, y_m, heading_rad)` in the common frame.
/// - returns `[n, n, steps, 7]`.
pub fn transform_all_pairs(states: Tensor<3>, boxes: Tensor<2>) -> Tensor<4> {
    let [n, steps, k] = states.dims();
    let states_u = states.unsqueeze_dim::<4>(1).expand([n, n, steps, k]); // [n, n, steps, 7]
    let states_u = states_u.reshape([n * n, steps, k]); // [n * n, steps, 7]
    let from = boxes
        .clone()
        .unsqueeze_dim::<3>(1)
        .expand([n, n, 3])
        .reshape([n * n, 3]); // [n * n, 3]
    let to = boxes
        .unsqueeze_dim::<3>(0)
        .expand([n, n, 3])
        .reshape([n * n, 3]); // [n * n, 3]
    let moved = transform_states(states_u, from, to); // [n * n, steps, 7]
    moved.reshape([n, n, steps, k]) // [n, n, steps, 7]
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::tensor::{Device, TensorData};
    use std::f32::consts::FRAC_PI_2;

    fn values<const D: usize>(t: Tensor<D>) -> Vec<f32> {
        t.into_data().try_to_vec::<f32>().expect("f32 tensor")
    }

    /// u at (10, 0) heading 90 deg, v at the origin heading 0: u's (1, 0) is v's (10, 1); sigma (2, 1) becomes
    /// (1, 2), rho stays 0; eta 0.3 becomes 0.3 + pi / 2; kappa is kept.
    #[test]
    fn hand_case_matches_closed_form() {
        let device = Device::flex();
        let states = Tensor::<3>::from_data(
            TensorData::new(vec![1.0f32, 0.0, 2.0, 1.0, 0.0, 0.3, 5.0], [1, 1, 7]),
            &device,
        );
        let from = Tensor::<2>::from_data(
            TensorData::new(vec![10.0f32, 0.0, FRAC_PI_2], [1, 3]),
            &device,
        );
        let to = Tensor::<2>::from_data(TensorData::new(vec![0.0f32, 0.0, 0.0], [1, 3]), &device);
        let out = values(transform_states(states, from, to));
        let expected = [10.0f32, 1.0, 1.0, 2.0, 0.0, 0.3 + FRAC_PI_2, 5.0];
        for (i, (g, e)) in out.iter().zip(expected).enumerate() {
            assert!((g - e).abs() < 1e-5, "value {i}: {g} vs {e}");
        }
    }

    /// Rotating a correlated covariance by 90 deg swaps the sigmas and negates rho.
    #[test]
    fn quarter_turn_swaps_sigmas_and_negates_rho() {
        let device = Device::flex();
        let states = Tensor::<3>::from_data(
            TensorData::new(vec![0.0f32, 0.0, 3.0, 0.5, 0.6, 0.0, 1.0], [1, 1, 7]),
            &device,
        );
        let from = Tensor::<2>::from_data(
            TensorData::new(vec![0.0f32, 0.0, FRAC_PI_2], [1, 3]),
            &device,
        );
        let to = Tensor::<2>::zeros([1, 3], &device);
        let out = values(transform_states(states, from, to));
        assert!(
            (out[2] - 0.5).abs() < 1e-5 && (out[3] - 3.0).abs() < 1e-5,
            "{out:?}"
        );
        assert!((out[4] + 0.6).abs() < 1e-5, "{out:?}");
    }

    /// T_vu(T_uv(o_u)) = o_u for every ordered pair, and `[u, u]` is the identity.
    #[test]
    fn applied_then_inverted_is_identity() {
        let device = Device::flex();
        let (n, steps) = (4usize, 3usize);
        let mut data = Vec::with_capacity(n * steps * STATE_DIM);
        for i in 0..n {
            for t in 0..steps {
                let k = (i * steps + t) as f32;
                data.extend_from_slice(&[
                    0.5 * k - 2.0,
                    1.5 - 0.3 * k,
                    0.5 + 0.1 * k,
                    1.2 + 0.05 * k,
                    -0.8 + 0.13 * k,
                    -2.9 + 0.45 * k,
                    0.1 + k,
                ]);
            }
        }
        let states = Tensor::<3>::from_data(
            TensorData::new(data.clone(), [n, steps, STATE_DIM]),
            &device,
        );
        let boxes_data = vec![
            3.0f32, -1.0, 0.4, -5.0, 2.0, 2.5, 0.5, 7.0, -1.9, 12.0, 4.0, 3.1,
        ];
        let boxes = Tensor::<2>::from_data(TensorData::new(boxes_data, [n, 3]), &device);
        let pairs = transform_all_pairs(states, boxes.clone()); // [n, n, steps, 7]
        assert_eq!(pairs.dims(), [n, n, steps, STATE_DIM]);
        let own = values(pairs.clone());
        let flat = pairs.reshape([n * n, steps, STATE_DIM]);
        let from = boxes
            .clone()
            .unsqueeze_dim::<3>(0)
            .expand([n, n, 3])
            .reshape([n * n, 3]); // v
        let to = boxes
            .unsqueeze_dim::<3>(1)
            .expand([n, n, 3])
            .reshape([n * n, 3]); // u
        let back = values(transform_states(flat, from, to));
        for u in 0..n {
            for v in 0..n {
                for t in 0..steps {
                    for k in 0..STATE_DIM {
                        let orig = data[(u * steps + t) * STATE_DIM + k];
                        let idx = ((u * n + v) * steps + t) * STATE_DIM + k;
                        assert!(
                            (back[idx] - orig).abs() < 1e-4,
                            "({u}, {v}, {t}, {k}): {} vs {orig}",
                            back[idx]
                        );
                        if u == v {
                            assert!((own[idx] - orig).abs() < 1e-4, "diagonal ({u}, {t}, {k})");
                        }
                    }
                }
            }
        }
    }
}
