//! The second stage: per-actor features (Rotated RoI Align + CNN_R, or feature indexing for `mlp`), the initial
//! output state, and the spatially-aware GNN (K propagation steps with shared edge, aggregate, update and output
//! functions), for every [`Variant`].
//!
//! Output states are `[n, steps, 7]`: `mu_x, mu_y, sigma_x, sigma_y, rho, eta, kappa` per future step in each
//! actor's frame (x along its box heading). They are built from 7 raw values per step so that they are valid by
//! construction: `mu = raw x 10 m/s x t` (the scale of a displacement at urban speed), `sigma = softplus(raw) +
//! 0.01 m`, `rho = 0.99 tanh(raw)`, `eta = raw` (radians; the Von Mises is periodic), `kappa = 50
//! softplus(raw) + 0.01`.
//!
//! Messages `m_{u->v}` are computed for every ordered pair with `u != v` by a 3-layer MLP over
//! - `gnn`: `h_u, h_v`;
//! - `gnn_global_boxes`: those and both boxes in the BEV frame;
//! - `gnn_relative_boxes`: `h_u, h_v`, u's box in v's frame, v's box in its own frame;
//! - `spagnn`: those and a 2-layer MLP of `T_uv(o_u)` (u's output state moved into v's frame), and `o_v`.
//!
//! A box is given as `(x / 20 m, y / 20 m, ln(l / 4.5 m), ln(w / 2 m), sin heading, cos heading)` and an output
//! state per step as `(mu_x / 10 m, mu_y / 10 m, ln sigma_x, ln sigma_y, rho, sin eta, cos eta, ln kappa)`.
//! Aggregation is the feature-wise max over senders (a dense masked max); a node without neighbours gets a zero
//! message. The update is a GRU cell, the output function O a 2-layer MLP.

use burn::module::Module;
use burn::nn::{Linear, LinearConfig};
use burn::tensor::activation::{relu, sigmoid, softplus, tanh};
use burn::tensor::{Bool, Device, Tensor, TensorData};

use crate::backbone::ConvGn;
use crate::config::{STEP_S, SpagnnConfig, Variant};
use crate::detect::{BevBox, boxes_tensor};
use crate::rroi::{Rroi, RroiConfig};
use crate::transform::{STATE_DIM, transform_all_pairs};

/// Features of an output state per step (see the module doc).
pub const STATE_FEATURES: usize = 8;
/// Features of a box.
pub const BOX_FEATURES: usize = 6;

/// A 2- or 3-layer MLP with ReLU between layers.
#[derive(Module, Debug)]
pub struct Mlp {
    layers: Vec<Linear>,
}

impl Mlp {
    /// Layer sizes `dims[0] -> dims[1] -> ...`.
    pub fn new(dims: &[usize], device: &Device) -> Self {
        Self { layers: dims.windows(2).map(|d| LinearConfig::new(d[0], d[1]).init(device)).collect() }
    }

    /// `[n, dims[0]]` -> `[n, dims.last()]`.
    pub fn forward(&self, x: Tensor<2>) -> Tensor<2> {
        self.forward_after_first(self.layers[0].forward(x))
    }

    /// Rows `start .. start + len` of the first layer's weight (`[dims[0], dims[1]]`): the part of its product
    /// that reads input features `start .. start + len`.
    fn first_rows(&self, start: usize, len: usize) -> Tensor<2> {
        self.layers[0].weight.val().narrow(0, start, len)
    }

    /// The rest of the MLP on the first layer's output (before its activation), `[n, dims[1]]`.
    fn forward_after_first(&self, mut x: Tensor<2>) -> Tensor<2> {
        for l in &self.layers[1..] {
            x = l.forward(relu(x));
        }
        x
    }
}

/// A GRU cell: `r = s(W_r a + U_r h)`, `z = s(W_z a + U_z h)`, `n = tanh(W_n a + r * (U_n h))`,
/// `h' = (1 - z) * n + z * h`.
#[derive(Module, Debug)]
pub struct GruCell {
    input: Linear,
    hidden: Linear,
    size: usize,
}

impl GruCell {
    /// A cell with inputs of `input` features and a state of `hidden`.
    pub fn new(input: usize, hidden: usize, device: &Device) -> Self {
        Self { input: LinearConfig::new(input, 3 * hidden).init(device), hidden: LinearConfig::new(hidden, 3 * hidden).init(device), size: hidden }
    }

    /// `a`: `[n, input]`, `h`: `[n, hidden]` -> `[n, hidden]`.
    pub fn forward(&self, a: Tensor<2>, h: Tensor<2>) -> Tensor<2> {
        let s = self.size;
        let gi = self.input.forward(a);
        let gh = self.hidden.forward(h.clone());
        let r = sigmoid(gi.clone().narrow(1, 0, s) + gh.clone().narrow(1, 0, s));
        let z = sigmoid(gi.clone().narrow(1, s, s) + gh.clone().narrow(1, s, s));
        let n = tanh(gi.narrow(1, 2 * s, s) + r * gh.narrow(1, 2 * s, s));
        (z.clone().neg() + 1.0) * n + z * h
    }
}

/// Raw `[n, steps * 7]` -> valid output states `[n, steps, 7]` (see the module doc).
pub fn parametrize(raw: Tensor<2>, steps: usize) -> Tensor<3> {
    let [n, _] = raw.dims();
    let device = raw.device();
    let raw = raw.reshape([n, steps, STATE_DIM]);
    let t: Vec<f32> = (1..=steps).map(|k| 10.0 * STEP_S * k as f32).collect();
    let scale = Tensor::<3>::from_data(TensorData::new(t, [1, steps, 1]), &device);
    let part = |i: usize| raw.clone().narrow(2, i, 1);
    let mu = raw.clone().narrow(2, 0, 2) * scale;
    let sigma = softplus(raw.clone().narrow(2, 2, 2), 1.0) + 0.01;
    let rho = tanh(part(4)) * 0.99;
    let eta = part(5);
    let kappa = softplus(part(6), 1.0) * 50.0 + 0.01;
    Tensor::cat(vec![mu, sigma, rho, eta, kappa], 2)
}

/// Output states `[n, steps, 7]` -> features `[n, steps * 8]`.
pub fn state_features(states: Tensor<3>) -> Tensor<2> {
    let [n, steps, _] = states.dims();
    let part = |i: usize, k: usize| states.clone().narrow(2, i, k);
    let eta = part(5, 1);
    let f = Tensor::cat(vec![part(0, 2) / 10.0, part(2, 2).log(), part(4, 1), eta.clone().sin(), eta.cos(), part(6, 1).log()], 2);
    f.reshape([n, steps * STATE_FEATURES])
}

/// Every actor's output state moved into every actor's frame, as features: row `v n + u` is
/// `state_features(T_uv(o_u))`, `[n n, steps * 8]` from states `[n, steps, 7]` and boxes `[n, 3]`.
/// `flex` takes one fused kernel for it ([`crate::pair_kernels`]), other backends burn's ops.
fn moved_state_features(states: Tensor<3>, boxes: Tensor<2>) -> Tensor<2> {
    if let Some(features) = crate::pair_kernels::moved_state_features(&states, &boxes) {
        return features;
    }
    let [n, steps, _] = states.dims();
    let moved = transform_all_pairs(states, boxes).swap_dims(0, 1); // [v, u, steps, 7]
    state_features(moved.reshape([n * n, steps, STATE_DIM]))
}

fn box_features(b: &BevBox, x: f32, y: f32, heading: f32) -> [f32; BOX_FEATURES] {
    [x / 20.0, y / 20.0, (b.length.max(0.1) / 4.5).ln(), (b.width.max(0.1) / 2.0).ln(), heading.sin(), heading.cos()]
}

/// The per-pair box features, `[v, u]` order (receiver first), `[n * n, 2 * 6]`: global boxes or u relative to v
/// and v in its own frame.
fn pair_box_features(boxes: &[BevBox], relative: bool, device: &Device) -> Tensor<2> {
    let n = boxes.len();
    let mut data = Vec::with_capacity(n * n * 2 * BOX_FEATURES);
    for v in boxes {
        for u in boxes {
            if relative {
                let (c, s) = (v.heading.cos(), v.heading.sin());
                let (dx, dy) = (u.x - v.x, u.y - v.y);
                data.extend(box_features(u, c * dx + s * dy, -s * dx + c * dy, u.heading - v.heading));
                data.extend(box_features(v, 0.0, 0.0, 0.0));
            } else {
                data.extend(box_features(u, u.x, u.y, u.heading));
                data.extend(box_features(v, v.x, v.y, v.heading));
            }
        }
    }
    Tensor::<2>::from_data(TensorData::new(data, [n * n, 2 * BOX_FEATURES]), device)
}

/// The second stage of one configuration.
#[derive(Module, Debug)]
pub struct SecondStage {
    rroi: Rroi,
    cnn_r: Vec<ConvGn>,
    init: Mlp,
    edge: Option<Mlp>,
    state_embed: Option<Mlp>,
    gru: Option<GruCell>,
    output: Option<Mlp>,
    e2e: Option<crate::e2e::E2eStage>,
    steps: usize,
    future_steps: usize,
    hidden: usize,
    variant_code: usize,
}

impl SecondStage {
    /// The second stage of `cfg` over a feature map of `header_width` channels.
    pub fn new(cfg: &SpagnnConfig, device: &Device) -> Self {
        let variant = cfg.variant;
        let r = &cfg.rroi;
        let rroi_cfg = RroiConfig::new()
            .with_x_min_m(cfg.input.x_min_m)
            .with_y_min_m(cfg.input.y_min_m)
            .with_cell_m(cfg.feature_cell_m());
        // `mlp` indexes the feature map at the box centre: a region of one pixel, sampled at the centre.
        let rroi_cfg = if variant == Variant::Mlp {
            rroi_cfg.with_ahead_m(0.0).with_behind_m(0.0).with_half_width_m(0.0).with_pixel_m(1.0)
        } else {
            rroi_cfg.with_ahead_m(r.ahead_m).with_behind_m(r.behind_m).with_half_width_m(r.half_width_m).with_pixel_m(r.pixel_m)
        };
        let g = &cfg.gnn;
        let steps_out = cfg.future_steps * STATE_DIM;
        let (cnn_r, hidden) = if variant == Variant::Mlp {
            (Vec::new(), cfg.header_width)
        } else {
            let mut c = cfg.header_width;
            let mut convs = Vec::new();
            for &w in &g.cnn_r_widths {
                convs.push(ConvGn::new(c, w, 3, 2, device));
                c = w;
            }
            (convs, c)
        };
        let init = Mlp::new(&[hidden, g.mlp_hidden, steps_out], device);
        let (edge, state_embed, gru, output) = if variant.uses_gnn() {
            let state_in = cfg.future_steps * STATE_FEATURES;
            let edge_in = 2 * hidden
                + match variant {
                    Variant::Gnn => 0,
                    Variant::GnnGlobalBoxes | Variant::GnnRelativeBoxes => 2 * BOX_FEATURES,
                    _ => 2 * BOX_FEATURES + g.state_embed + state_in,
                };
            let state_embed = (variant == Variant::Spagnn).then(|| Mlp::new(&[state_in, g.state_embed, g.state_embed], device));
            (
                Some(Mlp::new(&[edge_in, g.edge_hidden, g.edge_hidden, g.edge_hidden], device)),
                state_embed,
                Some(GruCell::new(g.edge_hidden, hidden, device)),
                Some(Mlp::new(&[hidden, g.mlp_hidden, steps_out], device)),
            )
        } else {
            (None, None, None, None)
        };
        let e2e = variant.is_e2e().then(|| crate::e2e::E2eStage::new(variant, hidden, g.mlp_hidden, cfg.future_steps, device));
        Self {
            rroi: rroi_cfg.init(),
            cnn_r,
            init,
            edge,
            state_embed,
            gru,
            output,
            e2e,
            steps: g.steps,
            future_steps: cfg.future_steps,
            hidden,
            variant_code: Variant::ALL.iter().position(|v| *v == variant).unwrap_or(0),
        }
    }

    fn variant(&self) -> Variant {
        Variant::ALL[self.variant_code.min(Variant::ALL.len() - 1)]
    }

    /// Hidden-state size.
    pub fn hidden(&self) -> usize {
        self.hidden
    }

    /// Initial hidden states `[n, hidden]` of `boxes` read from one sample's feature map `[1, c, h, w]`.
    pub fn initial_hidden(&self, features: Tensor<4>, boxes: &[BevBox]) -> Tensor<2> {
        pool(self.actor_maps(features, boxes))
    }

    /// Each box's RRoI region through CNN_R, `[n, c, h, w]`, from one sample's feature map `[1, c, h, w]`.
    fn actor_maps(&self, features: Tensor<4>, boxes: &[BevBox]) -> Tensor<4> {
        let device = features.device();
        let mut x = self.rroi.forward(features, boxes_tensor(boxes, &device).unsqueeze_dim::<3>(0)); // [n, c, oh, ow]
        for c in &self.cnn_r {
            x = c.forward(x);
        }
        x
    }

    /// Output states `[n, future_steps, 7]` of `boxes` (in each box's frame) from one sample's feature map
    /// `[1, c, h, w]`; `n >= 1`.
    pub fn forward(&self, features: Tensor<4>, boxes: &[BevBox]) -> Tensor<3> {
        let device = features.device();
        let n = boxes.len();
        if let Some(e2e) = &self.e2e {
            let maps = self.actor_maps(features, boxes);
            return e2e.forward(pool(maps.clone()), maps, boxes);
        }
        let mut h = self.initial_hidden(features, boxes);
        let mut o = parametrize(self.init.forward(h.clone()), self.future_steps);
        let (Some(edge), Some(gru), Some(output)) = (&self.edge, &self.gru, &self.output) else { return o };
        let variant = self.variant();
        let pair_boxes = match variant {
            Variant::GnnGlobalBoxes => Some(pair_box_features(boxes, false, &device)),
            Variant::GnnRelativeBoxes | Variant::Spagnn => Some(pair_box_features(boxes, true, &device)),
            _ => None,
        };
        let boxes_t = boxes_tensor(boxes, &device);
        let mut diagonal = vec![false; n * n];
        for i in 0..n {
            diagonal[i * n + i] = true;
        }
        let diagonal = Tensor::<3, Bool>::from_data(TensorData::new(diagonal, [n, n, 1]), &device);
        for _ in 0..self.steps {
            if n < 2 {
                // No neighbour: zero messages.
                let a = Tensor::<2>::zeros([n, edge_out(edge)], &device);
                h = gru.forward(a, h);
                o = parametrize(output.forward(h.clone()), self.future_steps);
                continue;
            }
            let mut pairwise = Vec::new();
            if let Some(b) = &pair_boxes {
                pairwise.push(b.clone());
            }
            if let Some(embed) = &self.state_embed {
                pairwise.push(embed.forward(moved_state_features(o.clone(), boxes_t.clone())));
            }
            let pairwise = (!pairwise.is_empty()).then(|| Tensor::cat(pairwise, 1));
            let own = self.state_embed.is_some().then(|| state_features(o.clone())); // [v, steps * 8]
            let messages = edge.forward_after_first(edge_first_layer(edge, h.clone(), pairwise, own)); // [n * n, m]
            let m = messages.dims()[1];
            let messages = messages.reshape([n, n, m]).mask_fill(diagonal.clone().expand([n, n, m]), -1.0e9);
            let a = messages.max_dim(1).reshape([n, m]);
            h = gru.forward(a, h);
            o = parametrize(output.forward(h.clone()), self.future_steps);
        }
        o
    }
}

/// The spatial max of per-actor maps `[n, c, h, w]` -> `[n, c]`.
fn pool(x: Tensor<4>) -> Tensor<2> {
    let [n, c, h, w] = x.dims();
    x.reshape([n, c, h * w]).max_dim(2).reshape([n, c])
}

/// The edge MLP's first layer (before its activation) over each pair's input `(h_u, h_v, pairwise, own_v)`,
/// `[n n, e]` in `[v, u]` order, as the sum of its parts' products: the parts that depend on u alone or on v
/// alone (`h`: `[n, hidden]`, `own`: `[n, f]`) are multiplied once per actor and broadcast over the pairs, not
/// once per pair (the same sum as `edge.layers[0]` over the concatenated `[n n, 2 hidden + k + f]` input, up
/// to float rounding). `pairwise`: `[n n, k]`.
fn edge_first_layer(edge: &Mlp, h: Tensor<2>, pairwise: Option<Tensor<2>>, own: Option<Tensor<2>>) -> Tensor<2> {
    let [n, hd] = h.dims();
    let from_u = h.clone().matmul(edge.first_rows(0, hd)).unsqueeze_dim::<3>(0); // [1, u, e]
    let from_v = h.matmul(edge.first_rows(hd, hd)).unsqueeze_dim::<3>(1); // [v, 1, e]
    let mut pre = from_u + from_v; // [v, u, e]
    let e = pre.dims()[2];
    let mut offset = 2 * hd;
    if let Some(x) = pairwise {
        let k = x.dims()[1];
        pre = pre + x.matmul(edge.first_rows(offset, k)).reshape([n, n, e]);
        offset += k;
    }
    if let Some(own) = own {
        let f = own.dims()[1];
        pre = pre + own.matmul(edge.first_rows(offset, f)).unsqueeze_dim::<3>(1);
    }
    if let Some(bias) = &edge.layers[0].bias {
        pre = pre + bias.val().unsqueeze_dim::<2>(0).unsqueeze_dim::<3>(0);
    }
    pre.reshape([n * n, e])
}

fn edge_out(edge: &Mlp) -> usize {
    edge.layers.last().map(|l| l.weight.dims()[0]).unwrap_or(0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::InputConfig;

    fn cfg(variant: Variant) -> SpagnnConfig {
        let input = InputConfig { lidar_channels: 5, map_channels: 3, nx: 60, ny: 40, x_min_m: -12.0, y_min_m: -8.0, voxel_m: 0.4 };
        SpagnnConfig { variant, ..SpagnnConfig::tiny(input) }
    }

    fn boxes() -> Vec<BevBox> {
        vec![
            BevBox { x: 0.0, y: 0.0, heading: 0.0, length: 4.5, width: 1.8 },
            BevBox { x: 6.0, y: 2.0, heading: 1.2, length: 4.0, width: 1.9 },
            BevBox { x: -5.0, y: -3.0, heading: -2.0, length: 5.0, width: 2.0 },
        ]
    }

    #[test]
    fn every_variant_outputs_valid_states() {
        let device = Device::flex();
        for v in Variant::ALL {
            let c = cfg(v);
            let stage = SecondStage::new(&c, &device);
            let (h4, w4) = c.feature_size();
            let features = Tensor::<4>::random([1, c.header_width, h4, w4], burn::tensor::Distribution::Normal(0.0, 1.0), &device);
            for n in [1, 3] {
                let o = stage.forward(features.clone(), &boxes()[..n]);
                assert_eq!(o.dims(), [n, c.future_steps, STATE_DIM], "{}", v.name());
                let values: Vec<f32> = o.into_data().try_to_vec::<f32>().unwrap();
                for step in values.chunks(STATE_DIM) {
                    assert!(step.iter().all(|x| x.is_finite()), "{}: {step:?}", v.name());
                    assert!(step[2] > 0.0 && step[3] > 0.0 && step[4].abs() < 1.0 && step[6] > 0.0, "{}: {step:?}", v.name());
                }
            }
        }
    }

    /// The first layer as a sum of parts equals the layer over the concatenated pair input.
    #[test]
    fn edge_first_layer_equals_the_concatenated_input() {
        let device = Device::flex();
        device.seed(3);
        let (n, hd, k, f, e) = (5, 8, 6, 4, 7);
        let edge = Mlp::new(&[2 * hd + k + f, e, e], &device);
        let normal = burn::tensor::Distribution::Normal(0.0, 1.0);
        let h = Tensor::<2>::random([n, hd], normal, &device);
        let pairwise = Tensor::<2>::random([n * n, k], normal, &device);
        let own = Tensor::<2>::random([n, f], normal, &device);
        let h_u = h.clone().unsqueeze_dim::<3>(0).expand([n, n, hd]).reshape([n * n, hd]);
        let h_v = h.clone().unsqueeze_dim::<3>(1).expand([n, n, hd]).reshape([n * n, hd]);
        let own_v = own.clone().unsqueeze_dim::<3>(1).expand([n, n, f]).reshape([n * n, f]);
        let want: Vec<f32> = edge.layers[0].forward(Tensor::cat(vec![h_u, h_v, pairwise.clone(), own_v], 1)).into_data().try_to_vec().unwrap();
        let got: Vec<f32> = edge_first_layer(&edge, h, Some(pairwise), Some(own)).into_data().try_to_vec().unwrap();
        assert_eq!(got.len(), n * n * e);
        for (g, w) in got.iter().zip(&want) {
            assert!((g - w).abs() < 1e-5 * (1.0 + w.abs()), "{g} vs {w}");
        }
    }

    #[test]
    fn gru_cell_closed_form() {
        let device = Device::flex();
        let cell = GruCell::new(2, 1, &device);
        let a = Tensor::<2>::from_data(TensorData::new(vec![0.3f32, -0.2], [1, 2]), &device);
        let h = Tensor::<2>::from_data(TensorData::new(vec![0.5f32], [1, 1]), &device);
        let w_i: Vec<f32> = cell.input.weight.val().into_data().try_to_vec::<f32>().unwrap(); // [2, 3] (in, out)
        let b_i: Vec<f32> = cell.input.bias.as_ref().unwrap().val().into_data().try_to_vec::<f32>().unwrap();
        let w_h: Vec<f32> = cell.hidden.weight.val().into_data().try_to_vec::<f32>().unwrap(); // [1, 3]
        let b_h: Vec<f32> = cell.hidden.bias.as_ref().unwrap().val().into_data().try_to_vec::<f32>().unwrap();
        let gi = |k: usize| 0.3 * w_i[k] - 0.2 * w_i[3 + k] + b_i[k];
        let gh = |k: usize| 0.5 * w_h[k] + b_h[k];
        let s = |x: f32| 1.0 / (1.0 + (-x).exp());
        let (r, z) = (s(gi(0) + gh(0)), s(gi(1) + gh(1)));
        let nn = (gi(2) + r * gh(2)).tanh();
        let want = (1.0 - z) * nn + z * 0.5;
        let got: Vec<f32> = cell.forward(a, h).into_data().try_to_vec::<f32>().unwrap();
        assert!((got[0] - want).abs() < 1e-5, "{} vs {want}", got[0]);
    }
}
