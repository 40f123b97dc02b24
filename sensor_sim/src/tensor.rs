//! A dense three-axis tensor in channel-major order: the BEV occupancy and the map raster.

/// A dense channel-major tensor `[channels, rows, columns]` (burn's and PyTorch's CHW), row-major in memory:
/// element `(c, iy, ix)` is at `(c * rows + iy) * columns + ix`. Rows are y cells (row 0 at `y_min_m`, the
/// right edge), columns are x cells (column 0 at `x_min_m`, the rear edge).
#[derive(Debug, Clone, PartialEq)]
pub struct Tensor3<T> {
    /// `[channels, rows, columns]`.
    pub shape: [usize; 3],
    /// `shape[0] * shape[1] * shape[2]` elements.
    pub data: Vec<T>,
}

impl<T: Copy> Tensor3<T> {
    /// A tensor of one value.
    pub fn filled(shape: [usize; 3], value: T) -> Self {
        Self { shape, data: vec![value; shape[0] * shape[1] * shape[2]] }
    }

    /// The flat index of `(c, iy, ix)`.
    #[inline]
    pub fn index(&self, c: usize, iy: usize, ix: usize) -> usize {
        (c * self.shape[1] + iy) * self.shape[2] + ix
    }

    /// The element at `(c, iy, ix)`, `None` outside the shape.
    pub fn get(&self, c: usize, iy: usize, ix: usize) -> Option<T> {
        let [nc, ny, nx] = self.shape;
        if c < nc && iy < ny && ix < nx { self.data.get(self.index(c, iy, ix)).copied() } else { None }
    }

    /// One channel as a `rows * columns` slice.
    ///
    /// # Panics
    /// If `c >= shape[0]`.
    pub fn channel(&self, c: usize) -> &[T] {
        let plane = self.shape[1] * self.shape[2];
        &self.data[c * plane..(c + 1) * plane]
    }
}
