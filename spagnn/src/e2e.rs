//! The end-to-end adapted baselines of the paper's appendix: our backbone and per-actor RRoI features, with
//! the second stage replaced by another work's interaction operator and trajectory decoder. Each unrolls an
//! LSTM cell from the current time over the future steps (hidden state initialised from the actor's
//! features) and emits the same 7 raw values per step as the other variants (see [`crate::relational`]):
//!
//! - `e2e_slstm` (Social LSTM, Alahi et al. 2016): at every step each actor pools its neighbours' LSTM
//!   hidden states (projected to 16 features) into a 4 x 4 grid of 5 m cells around it, in its frame, at the
//!   positions predicted so far; the LSTM input is that social tensor embedded, with the actor's own predicted
//!   displacement embedded.
//! - `e2e_csp` (Convolutional Social Pooling, Deo and Trivedi 2018), its LSTM encoder removed: the social
//!   tensor, a 13 x 3 grid (4.5 m along, 3.6 m across the actor's heading, i.e. car lengths by lanes), is filled
//!   with the neighbours' per-actor features (projected to 32), convolved (3 x 3 to 64, 3 x 1 to 16, max pool
//!   2 x 1) and, with the actor's own features, fed to the LSTM decoder at every step.
//! - `e2e_carnet` (CAR-Net, Sadeghian et al. 2018): the RRoI feature map after CNN_R is the scene; at every
//!   step a soft attention over its cells, conditioned on the LSTM state, gives a context vector that, with the
//!   per-actor features as the motion context, is the LSTM input.
//!
//! Grid assignment is computed from values (not differentiated); everything else is.

use burn::module::Module;
use burn::nn::conv::{Conv2d, Conv2dConfig};
use burn::nn::{Linear, LinearConfig};
use burn::tensor::activation::{relu, sigmoid, softmax, tanh};
use burn::tensor::module::max_pool2d;
use burn::tensor::ops::MaxPoolOptions;
use burn::tensor::{Device, Tensor, TensorData};

use crate::config::{STEP_S, Variant};
use crate::detect::BevBox;
use crate::relational::parametrize;
use crate::transform::STATE_DIM;

/// An LSTM cell: gates `i, f, g, o` from `W x + U h`; `c' = s(f) c + s(i) tanh(g)`, `h' = s(o) tanh(c')`.
#[derive(Module, Debug)]
pub struct LstmCell {
    input: Linear,
    hidden: Linear,
    size: usize,
}

impl LstmCell {
    /// A cell with inputs of `input` features and states of `hidden`.
    pub fn new(input: usize, hidden: usize, device: &Device) -> Self {
        Self { input: LinearConfig::new(input, 4 * hidden).init(device), hidden: LinearConfig::new(hidden, 4 * hidden).init(device), size: hidden }
    }

    /// One step: `x` `[n, input]`, `(h, c)` `[n, hidden]` each.
    pub fn forward(&self, x: Tensor<2>, h: Tensor<2>, c: Tensor<2>) -> (Tensor<2>, Tensor<2>) {
        let s = self.size;
        let g = self.input.forward(x) + self.hidden.forward(h);
        let gate = |k: usize| g.clone().narrow(1, k * s, s);
        let c = sigmoid(gate(1)) * c + sigmoid(gate(0)) * tanh(gate(2));
        let h = sigmoid(gate(3)) * tanh(c.clone());
        (h, c)
    }
}

/// Social LSTM's pooling grid: cells a side and cell size.
const SLSTM_GRID: usize = 4;
const SLSTM_CELL_M: f32 = 5.0;
const SLSTM_POOLED: usize = 16;
/// CSP's social tensor: cells along and across the heading, and their sizes.
const CSP_ALONG: usize = 13;
const CSP_ACROSS: usize = 3;
const CSP_ALONG_M: f32 = 4.5;
const CSP_ACROSS_M: f32 = 3.6;
const CSP_FEATURES: usize = 32;
/// Embedding widths.
const EMBED: usize = 32;

/// One end-to-end second stage.
#[derive(Module, Debug)]
pub struct E2eStage {
    kind: usize,
    h_init: Linear,
    lstm: LstmCell,
    out: Linear,
    pos_embed: Option<Linear>,
    social_proj: Option<Linear>,
    social_embed: Option<Linear>,
    csp_proj: Option<Linear>,
    csp_own: Option<Linear>,
    csp_conv1: Option<Conv2d>,
    csp_conv2: Option<Conv2d>,
    att_feat: Option<Linear>,
    att_hidden: Option<Linear>,
    att_score: Option<Linear>,
    steps: usize,
}

/// `mask[v][cell][u]` as a tensor `[n, cells, n]`, from the cell of u around v (`None`: outside or u == v).
fn occupancy(n: usize, cells: usize, cell_of: impl Fn(usize, usize) -> Option<usize>, device: &Device) -> Tensor<3> {
    let mut m = vec![0.0f32; n * cells * n];
    for v in 0..n {
        for u in 0..n {
            if u != v
                && let Some(c) = cell_of(v, u)
            {
                m[(v * cells + c) * n + u] = 1.0;
            }
        }
    }
    Tensor::<3>::from_data(TensorData::new(m, [n, cells, n]), device)
}

/// `(x, y)` of point `p` in the frame of box `b`.
fn in_frame(b: &BevBox, p: (f32, f32)) -> (f32, f32) {
    let (c, s) = (b.heading.cos(), b.heading.sin());
    let (dx, dy) = (p.0 - b.x, p.1 - b.y);
    (c * dx + s * dy, -s * dx + c * dy)
}

impl E2eStage {
    /// The stage of `variant` (one of the `e2e_*`) over per-actor features of `features` channels; `hidden`
    /// is the LSTM's state size, `future_steps` the steps to unroll.
    pub fn new(variant: Variant, features: usize, hidden: usize, future_steps: usize, device: &Device) -> Self {
        let lin = |a: usize, b: usize| LinearConfig::new(a, b).init(device);
        let kind = match variant {
            Variant::E2eSlstm => 0,
            Variant::E2eCsp => 1,
            _ => 2,
        };
        let input = match kind {
            0 => 2 * EMBED,
            1 => 16 * ((CSP_ALONG - 4) / 2) + EMBED,
            _ => 2 * features,
        };
        let some = |b: bool, l: Linear| b.then_some(l);
        Self {
            kind,
            h_init: lin(features, hidden),
            lstm: LstmCell::new(input, hidden, device),
            out: lin(hidden, STATE_DIM),
            pos_embed: some(kind == 0, lin(2, EMBED)),
            social_proj: some(kind == 0, lin(hidden, SLSTM_POOLED)),
            social_embed: some(kind == 0, lin(SLSTM_GRID * SLSTM_GRID * SLSTM_POOLED, EMBED)),
            csp_proj: some(kind == 1, lin(features, CSP_FEATURES)),
            csp_own: some(kind == 1, lin(features, EMBED)),
            csp_conv1: (kind == 1).then(|| Conv2dConfig::new([CSP_FEATURES, 64], [3, 3]).init(device)),
            csp_conv2: (kind == 1).then(|| Conv2dConfig::new([64, 16], [3, 1]).init(device)),
            att_feat: some(kind == 2, lin(features, EMBED)),
            att_hidden: some(kind == 2, lin(hidden, EMBED)),
            att_score: some(kind == 2, lin(EMBED, 1)),
            steps: future_steps,
        }
    }

    /// Output states `[n, steps, 7]` from the per-actor features `feat` `[n, c]`, the RRoI maps after CNN_R
    /// `maps` `[n, c, h, w]`, and the boxes.
    pub fn forward(&self, feat: Tensor<2>, maps: Tensor<4>, boxes: &[BevBox]) -> Tensor<3> {
        let device = feat.device();
        let n = boxes.len();
        let mut h = tanh(self.h_init.forward(feat.clone()));
        let mut c = Tensor::<2>::zeros(h.dims(), &device);
        let mut raws = Vec::with_capacity(self.steps);
        // CSP's context is fixed over the unroll; CAR-Net's scene cells are too.
        let csp_context = (self.kind == 1).then(|| self.csp_context(feat.clone(), boxes));
        let scene = (self.kind == 2).then(|| {
            let [_, ch, hh, ww] = maps.dims();
            maps.reshape([n, ch, hh * ww]).swap_dims(1, 2) // [n, L, c]
        });
        // Social LSTM: each actor's predicted displacement so far (its frame) and world position.
        let mut disp = vec![(0.0f32, 0.0f32); n];
        for k in 0..self.steps {
            let x = match self.kind {
                0 => {
                    let (Some(pos), Some(proj), Some(embed)) = (&self.pos_embed, &self.social_proj, &self.social_embed) else { unreachable!("built for kind 0") };
                    let world: Vec<(f32, f32)> = boxes
                        .iter()
                        .zip(&disp)
                        .map(|(b, d)| (b.x + b.heading.cos() * d.0 - b.heading.sin() * d.1, b.y + b.heading.sin() * d.0 + b.heading.cos() * d.1))
                        .collect();
                    let half = SLSTM_GRID as f32 * SLSTM_CELL_M / 2.0;
                    let cells = SLSTM_GRID * SLSTM_GRID;
                    let mask = occupancy(n, cells, |v, u| {
                        // Around v's predicted position, in v's (current) frame.
                        let pv = BevBox { x: world[v].0, y: world[v].1, ..boxes[v] };
                        let (rx, ry) = in_frame(&pv, world[u]);
                        let (ix, iy) = (((rx + half) / SLSTM_CELL_M).floor(), ((ry + half) / SLSTM_CELL_M).floor());
                        (ix >= 0.0 && iy >= 0.0 && (ix as usize) < SLSTM_GRID && (iy as usize) < SLSTM_GRID).then(|| ix as usize * SLSTM_GRID + iy as usize)
                    }, &device);
                    let pooled = mask.reshape([n * cells, n]).matmul(proj.forward(h.clone())).reshape([n, cells * SLSTM_POOLED]);
                    let d: Vec<f32> = disp.iter().flat_map(|d| [d.0 / 10.0, d.1 / 10.0]).collect();
                    let d = Tensor::<2>::from_data(TensorData::new(d, [n, 2]), &device);
                    Tensor::cat(vec![relu(pos.forward(d)), relu(embed.forward(pooled))], 1)
                }
                1 => csp_context.clone().unwrap_or_else(|| unreachable!("built for kind 1")),
                _ => {
                    let (Some(af), Some(ah), Some(score), Some(scene)) = (&self.att_feat, &self.att_hidden, &self.att_score, &scene) else { unreachable!("built for kind 2") };
                    let [_, l, ch] = scene.dims();
                    let keys = af.forward(scene.clone().reshape([n * l, ch])).reshape([n, l, EMBED]);
                    let query = ah.forward(h.clone()).unsqueeze_dim::<3>(1);
                    let e = score.forward(tanh(keys + query).reshape([n * l, EMBED])).reshape([n, l]);
                    let alpha = softmax(e, 1).unsqueeze_dim::<3>(2); // [n, L, 1]
                    let context = (scene.clone() * alpha).sum_dim(1).reshape([n, ch]);
                    Tensor::cat(vec![context, feat.clone()], 1)
                }
            };
            (h, c) = self.lstm.forward(x, h, c);
            let raw = self.out.forward(h.clone()); // [n, 7]
            if self.kind == 0 {
                // The displacement parametrize will give this step: raw mu x 10 m/s x t.
                let t = 10.0 * STEP_S * (k + 1) as f32;
                let v: Vec<f32> = raw.clone().narrow(1, 0, 2).into_data().convert::<f32>().try_to_vec::<f32>().unwrap_or_default();
                for (i, d) in disp.iter_mut().enumerate() {
                    *d = (v.get(2 * i).copied().unwrap_or(0.0) * t, v.get(2 * i + 1).copied().unwrap_or(0.0) * t);
                }
            }
            raws.push(raw);
        }
        parametrize(Tensor::cat(raws, 1), self.steps)
    }

    /// CSP: the convolved social tensor of each actor with its own features, `[n, 16 * 4 + 32]`.
    fn csp_context(&self, feat: Tensor<2>, boxes: &[BevBox]) -> Tensor<2> {
        let (Some(proj), Some(own), Some(c1), Some(c2)) = (&self.csp_proj, &self.csp_own, &self.csp_conv1, &self.csp_conv2) else { unreachable!("built for kind 1") };
        let device = feat.device();
        let n = boxes.len();
        let cells = CSP_ALONG * CSP_ACROSS;
        let mask = occupancy(n, cells, |v, u| {
            let (rx, ry) = in_frame(&boxes[v], (boxes[u].x, boxes[u].y));
            let ix = ((rx + CSP_ALONG as f32 * CSP_ALONG_M / 2.0) / CSP_ALONG_M).floor();
            let iy = ((ry + CSP_ACROSS as f32 * CSP_ACROSS_M / 2.0) / CSP_ACROSS_M).floor();
            (ix >= 0.0 && iy >= 0.0 && (ix as usize) < CSP_ALONG && (iy as usize) < CSP_ACROSS).then(|| ix as usize * CSP_ACROSS + iy as usize)
        }, &device);
        let social = mask.reshape([n * cells, n]).matmul(proj.forward(feat.clone())); // [n * cells, 32]
        let social = social.reshape([n, CSP_ALONG, CSP_ACROSS, CSP_FEATURES]).permute([0, 3, 1, 2]); // [n, 32, 13, 3]
        let x = relu(c1.forward(social)); // [n, 64, 11, 1]
        let x = relu(c2.forward(x)); // [n, 16, 9, 1]
        let x = max_pool2d(x, MaxPoolOptions::new([2, 1])); // [n, 16, 4, 1]
        let [_, ch, hh, ww] = x.dims();
        Tensor::cat(vec![x.reshape([n, ch * hh * ww]), relu(own.forward(feat))], 1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn device() -> Device {
        Device::flex()
    }

    fn features(n: usize, c: usize, seed: f32) -> (Tensor<2>, Tensor<4>) {
        let d = device();
        let f: Vec<f32> = (0..n * c).map(|i| (i as f32 * 0.37 + seed).sin()).collect();
        let m: Vec<f32> = (0..n * c * 9).map(|i| (i as f32 * 0.11 + seed).cos()).collect();
        (Tensor::<2>::from_data(TensorData::new(f, [n, c]), &d), Tensor::<4>::from_data(TensorData::new(m, [n, c, 3, 3]), &d))
    }

    fn bx(x: f32, y: f32) -> BevBox {
        BevBox { x, y, heading: 0.3, length: 4.5, width: 1.9 }
    }

    fn first_actor(stage: &E2eStage, boxes: &[BevBox], seed: f32) -> Vec<f32> {
        let (f, m) = features(boxes.len(), 8, seed);
        let out = stage.forward(f, m, boxes);
        assert_eq!(out.dims(), [boxes.len(), 30, STATE_DIM]);
        out.narrow(0, 0, 1).into_data().convert::<f32>().try_to_vec::<f32>().expect("f32")
    }

    fn stage(v: Variant) -> E2eStage {
        E2eStage::new(v, 8, 16, 30, &device())
    }

    #[test]
    fn social_baselines_see_a_neighbour_in_their_grid_and_nothing_outside_it() {
        for v in [Variant::E2eSlstm, Variant::E2eCsp] {
            let st = stage(v);
            let alone = first_actor(&st, &[bx(0.0, 0.0)], 0.0);
            // The same features for actor 0 whatever the neighbour: features() depends on the index only.
            let far = first_actor(&st, &[bx(0.0, 0.0), bx(200.0, 0.0)], 0.0);
            let near = first_actor(&st, &[bx(0.0, 0.0), bx(3.0, 1.0)], 0.0);
            let diff = alone.iter().zip(&far).map(|(a, b)| (a - b).abs()).fold(0.0f32, f32::max);
            assert!(diff < 1e-5, "{v:?}: a neighbour 200 m away changed the forecast by {diff}");
            let moved = alone.iter().zip(&near).map(|(a, b)| (a - b).abs()).fold(0.0f32, f32::max);
            assert!(moved > 1e-4, "{v:?}: a neighbour 3 m ahead did not change the forecast ({moved})");
        }
    }

    #[test]
    fn carnet_attends_to_its_scene_and_every_output_is_valid() {
        let st = stage(Variant::E2eCarnet);
        let a = first_actor(&st, &[bx(0.0, 0.0), bx(3.0, 1.0)], 0.0);
        let b = first_actor(&st, &[bx(0.0, 0.0), bx(3.0, 1.0)], 0.5);
        assert!(a.iter().zip(&b).any(|(x, y)| (x - y).abs() > 1e-4), "other scene features, same forecast");
        // Not a copy of one another: the three stages give different outputs on the same input.
        let boxes = [bx(0.0, 0.0), bx(3.0, 1.0)];
        let outs: Vec<Vec<f32>> = [Variant::E2eSlstm, Variant::E2eCsp, Variant::E2eCarnet].iter().map(|v| first_actor(&stage(*v), &boxes, 0.0)).collect();
        for (i, o) in outs.iter().enumerate() {
            for step in o.chunks(STATE_DIM) {
                assert!(step[2] > 0.0 && step[3] > 0.0 && step[4].abs() < 1.0 && step[6] > 0.0, "variant {i}: invalid step {step:?}");
            }
            for p in &outs[i + 1..] {
                assert!(o.iter().zip(p).any(|(x, y)| (x - y).abs() > 1e-4));
            }
        }
    }

    #[test]
    fn lstm_cell_closed_form_at_zero_weights_input() {
        let d = device();
        let cell = LstmCell::new(2, 3, &d);
        let x = Tensor::<2>::zeros([1, 2], &d);
        let h = Tensor::<2>::zeros([1, 3], &d);
        let c = Tensor::<2>::ones([1, 3], &d);
        let (h1, c1) = cell.forward(x, h, c);
        // With zero input and state the gates are the biases: c' = s(b_f) + s(b_i) tanh(b_g), h' = s(b_o) tanh(c').
        let b: Vec<f32> = (cell.input.bias.clone().expect("bias").val() + cell.hidden.bias.clone().expect("bias").val()).into_data().try_to_vec::<f32>().expect("f32");
        let s = |v: f32| 1.0 / (1.0 + (-v).exp());
        let c1: Vec<f32> = c1.into_data().try_to_vec::<f32>().expect("f32");
        let h1: Vec<f32> = h1.into_data().try_to_vec::<f32>().expect("f32");
        for k in 0..3 {
            let want_c = s(b[3 + k]) + s(b[k]) * b[6 + k].tanh();
            assert!((c1[k] - want_c).abs() < 1e-5, "{} vs {want_c}", c1[k]);
            assert!((h1[k] - s(b[9 + k]) * want_c.tanh()).abs() < 1e-5);
        }
    }
}
