//! Probe: burn-flex's conv2d forward against im2col + one GEMM, on the cpu preset's layer shapes.
use burn::backend::Flex;
use burn::backend::flex::FlexTensor;
use burn::backend::ops::{ConvOptions, ModuleOps};
use burn::tensor::TensorData;
use std::time::Instant;

fn t(shape: [usize; 4]) -> FlexTensor {
    let n: usize = shape.iter().product();
    FlexTensor::from_data(TensorData::new((0..n).map(|i| ((i * 7919) % 1000) as f32 / 1000.0 - 0.5).collect::<Vec<f32>>(), shape))
}

fn main() {
    let cases = [
        ("lidar stem", [1, 50, 100, 175], [16, 50, 3, 3], 2),
        ("lidar b0", [1, 16, 50, 88], [16, 16, 3, 3], 1),
        ("lidar b1 s2", [1, 16, 50, 88], [32, 16, 3, 3], 2),
        ("lidar b1", [1, 32, 25, 44], [32, 32, 3, 3], 1),
        ("lidar b3", [1, 128, 7, 11], [128, 128, 3, 3], 1),
        ("map stem", [1, 17, 100, 175], [8, 17, 3, 3], 2),
        ("map b0", [1, 8, 50, 88], [8, 8, 3, 3], 1),
        ("header 0", [1, 360, 25, 44], [128, 360, 3, 3], 1),
        ("header", [1, 128, 25, 44], [128, 128, 3, 3], 1),
        ("skip 1x1 s2", [1, 16, 50, 88], [32, 16, 1, 1], 2),
        ("cnn_r", [20, 128, 21, 13], [128, 128, 3, 3], 2),
    ];
    for (name, xs, ws, s) in cases {
        let (x, w) = (t(xs), t(ws));
        let p = ws[2] / 2;
        let o = ConvOptions::new([s, s], [p, p], [1, 1], 1);
        let time = |f: &dyn Fn() -> FlexTensor| {
            let _ = f();
            let mut v: Vec<f64> = (0..7).map(|_| { let t0 = Instant::now(); let _ = f(); t0.elapsed().as_secs_f64() * 1e3 }).collect();
            v.sort_by(f64::total_cmp);
            v[3]
        };
        let a = time(&|| Flex::conv2d(x.clone(), w.clone(), None, o.clone()));
        let b = time(&|| spagnn::kernels::forward_gemm(&x, &w, &o));
        let ya = Flex::conv2d(x.clone(), w.clone(), None, o.clone()).into_data().to_vec::<f32>().unwrap();
        let yb = spagnn::kernels::forward_gemm(&x, &w, &o).into_data().to_vec::<f32>().unwrap();
        let d = ya.iter().zip(&yb).map(|(p, q)| (p - q).abs()).fold(0.0f32, f32::max);
        println!("{name:12} flex {a:7.2} ms  gemm {b:7.2} ms  ratio {:.2}  max diff {d:.1e}", a / b);
    }
}
