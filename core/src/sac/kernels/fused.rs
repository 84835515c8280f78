//! The product with fused multiply-add for wasm builds with relaxed SIMD (`+relaxed-simd`), where
//! [`super::gemm`] sends every product instead of to the `gemm` crate.
//!
//! Why by hand: `gemm`'s wasm kernels multiply and add apart (simd128 has no fused multiply-add),
//! and no maintained crate has a relaxed-SIMD f32 product; `f32x4_relaxed_madd` becomes one
//! `vfmadd` on a CPU with FMA (V8, SpiderMonkey) in place of two instructions.
//!
//! The method is the textbook one at the sizes the update runs (inner dimensions up to a few
//! hundred, so no cache blocking): the right operand packed into panels of [`NR`] columns, the left
//! one into panels of [`MR`] rows, and an `MR x NR` tile of accumulators per pair of panels, each
//! element summed over the inner dimension in order. So an element's value depends on its row,
//! column and the inner dimension alone, never on how a caller cuts the product into blocks
//! (`gemm.rs`'s bit-for-bit tests hold), and the result is the same on every thread count.
//!
//! Relaxed madd may fuse or not depending on the CPU: one machine gives one run, but a browser on
//! a CPU without FMA rounds differently from one with it, as native `gemm` does between AVX2 and
//! SSE machines.
//!
//! The tiling is generic over [`Lanes`], four f32 lanes and a multiply-add: the wasm build uses
//! `v128` with relaxed madd; [`Scalar`] (plain `mul_add`) lets the native tests check the packing,
//! the edges and the strided writes against the definition.

use super::view::View;

/// Rows of the left operand per tile.
const MR: usize = 4;
/// Columns of the right operand per tile (two groups of four lanes).
const NR: usize = 8;

/// Four f32 lanes and the one fused operation the tile needs.
pub(super) trait Lanes: Copy {
    /// All lanes zero.
    fn zero() -> Self;
    /// Four consecutive values.
    fn load(src: &[f32; 4]) -> Self;
    /// One value in every lane.
    fn splat(x: f32) -> Self;
    /// `a * b + self` per lane.
    fn madd(self, a: Self, b: Self) -> Self;
    /// The four lanes.
    fn lanes(self) -> [f32; 4];
}

/// Four lanes as plain `f32`, fused with `mul_add`: the tests' stand-in for the SIMD lanes.
#[cfg(test)]
#[derive(Debug, Clone, Copy)]
pub(super) struct Scalar([f32; 4]);

#[cfg(test)]
impl Lanes for Scalar {
    fn zero() -> Self {
        Self([0.0; 4])
    }
    fn load(src: &[f32; 4]) -> Self {
        Self(*src)
    }
    fn splat(x: f32) -> Self {
        Self([x; 4])
    }
    fn madd(self, a: Self, b: Self) -> Self {
        Self(std::array::from_fn(|i| a.0[i].mul_add(b.0[i], self.0[i])))
    }
    fn lanes(self) -> [f32; 4] {
        self.0
    }
}

/// wasm's `v128` with relaxed SIMD's fused multiply-add.
#[cfg(all(target_arch = "wasm32", target_feature = "relaxed-simd"))]
#[derive(Debug, Clone, Copy)]
pub(super) struct Relaxed(core::arch::wasm32::v128);

#[cfg(all(target_arch = "wasm32", target_feature = "relaxed-simd"))]
impl Lanes for Relaxed {
    #[inline(always)]
    fn zero() -> Self {
        Self(core::arch::wasm32::f32x4_splat(0.0))
    }
    #[inline(always)]
    fn load(src: &[f32; 4]) -> Self {
        #[allow(unsafe_code)]
        // SAFETY: the 16 bytes read are exactly `src`'s four f32; wasm loads need no alignment.
        Self(unsafe { core::arch::wasm32::v128_load(src.as_ptr().cast()) })
    }
    #[inline(always)]
    fn splat(x: f32) -> Self {
        Self(core::arch::wasm32::f32x4_splat(x))
    }
    #[inline(always)]
    fn madd(self, a: Self, b: Self) -> Self {
        Self(core::arch::wasm32::f32x4_relaxed_madd(a.0, b.0, self.0))
    }
    #[inline(always)]
    fn lanes(self) -> [f32; 4] {
        use core::arch::wasm32::f32x4_extract_lane as lane;
        [lane::<0>(self.0), lane::<1>(self.0), lane::<2>(self.0), lane::<3>(self.0)]
    }
}

/// `dst = lhs @ rhs`, or `dst += lhs @ rhs` with `read_dst`, for views already checked by
/// [`super::gemm`] (shapes chain, both operands' views inside their slices). With `read_dst` off
/// the destination's elements are only written.
pub(super) fn product<L: Lanes>(dst: &mut DstSlots, lhs: &[f32], l: View, rhs: &[f32], r: View, read_dst: bool) {
    let (m, k, n) = (l.rows, l.cols, r.cols);
    if k == 0 {
        // A sum of nothing.
        for i in 0..m {
            for j in 0..n {
                dst.write(i, j, 0.0, read_dst);
            }
        }
        return;
    }
    let panels = n.div_ceil(NR);
    // The right operand as panels of NR columns, each k rows of NR (zeros past the last column).
    let mut packed_rhs = vec![0.0f32; panels * k * NR];
    for (p, panel) in packed_rhs.chunks_exact_mut(k * NR).enumerate() {
        for (kk, row) in panel.chunks_exact_mut(NR).enumerate() {
            for (j, slot) in row.iter_mut().enumerate().take(n.saturating_sub(p * NR)) {
                *slot = rhs[r.offset + kk * r.rs + (p * NR + j) * r.cs];
            }
        }
    }
    let mut packed_lhs = vec![0.0f32; k * MR];
    for i0 in (0..m).step_by(MR) {
        let rows = MR.min(m - i0);
        // The left operand's MR rows, inner index first (zeros past the last row).
        for (kk, col) in packed_lhs.chunks_exact_mut(MR).enumerate() {
            for (ii, slot) in col.iter_mut().enumerate() {
                *slot = if ii < rows { lhs[l.offset + (i0 + ii) * l.rs + kk * l.cs] } else { 0.0 };
            }
        }
        for (p, panel) in packed_rhs.chunks_exact(k * NR).enumerate() {
            let tile = tile::<L>(&packed_lhs, panel);
            let cols = NR.min(n - p * NR);
            for (ii, row) in tile.iter().enumerate().take(rows) {
                for (jj, &v) in row.iter().enumerate().take(cols) {
                    dst.write(i0 + ii, p * NR + jj, v, read_dst);
                }
            }
        }
    }
}

/// One `MR x NR` tile: `a` is MR rows packed inner index first, `b` NR columns packed row by row.
#[inline(always)]
fn tile<L: Lanes>(a: &[f32], b: &[f32]) -> [[f32; NR]; MR] {
    let mut acc = [[L::zero(); 2]; MR];
    for (a, b) in a.as_chunks::<MR>().0.iter().zip(b.as_chunks::<4>().0.as_chunks::<2>().0) {
        let (lo, hi) = (L::load(&b[0]), L::load(&b[1]));
        for (acc, &x) in acc.iter_mut().zip(a) {
            let x = L::splat(x);
            acc[0] = acc[0].madd(x, lo);
            acc[1] = acc[1].madd(x, hi);
        }
    }
    acc.map(|[lo, hi]| {
        let (lo, hi) = (lo.lanes(), hi.lanes());
        std::array::from_fn(|j| if j < 4 { lo[j] } else { hi[j - 4] })
    })
}

/// The destination view's elements, written through a pointer to its first element (gemm's own
/// contract: without `read_dst` they may be uninitialised, so no slice is ever made of them).
pub(super) struct DstSlots {
    first: *mut f32,
    view: View,
}

impl DstSlots {
    /// The elements of `view` counted from `first`.
    ///
    /// # Safety
    /// Every element `first + i * rs + j * cs` of the view must lie inside one allocation that
    /// nothing else reads or writes while the slots live; with accumulation they must be
    /// initialised.
    #[allow(unsafe_code)]
    pub(super) unsafe fn new(first: *mut f32, view: View) -> Self {
        Self { first, view }
    }

    #[inline(always)]
    fn write(&mut self, i: usize, j: usize, v: f32, accumulate: bool) {
        debug_assert!(i < self.view.rows && j < self.view.cols);
        #[allow(unsafe_code)]
        // SAFETY: `(i, j)` is inside the view (the callers loop over its rows and columns), so
        // `new`'s contract puts the element inside the allocation, initialised when read.
        unsafe {
            let at = self.first.add(i * self.view.rs + j * self.view.cs);
            at.write(if accumulate { at.read() + v } else { v });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn naive(l: &[f32], lv: View, r: &[f32], rv: View) -> Vec<f32> {
        let mut out = vec![0.0; lv.rows * rv.cols];
        for i in 0..lv.rows {
            for j in 0..rv.cols {
                out[i * rv.cols + j] = (0..lv.cols).fold(0.0f32, |acc, k| {
                    l[lv.offset + i * lv.rs + k * lv.cs].mul_add(r[rv.offset + k * rv.rs + j * rv.cs], acc)
                });
            }
        }
        out
    }

    #[test]
    fn every_tile_and_edge_is_the_fused_definition_bit_for_bit() {
        // Rows and columns on and off the tile sizes, strided and transposed operands.
        for (m, k, n) in [(2, 0, 3), (1, 1, 1), (4, 3, 8), (5, 7, 9), (13, 17, 23), (8, 1, 16), (3, 40, 2)] {
            let a: Vec<f32> = (0..m * k + 3).map(|x| (x as f32 * 0.37).sin()).collect();
            let b: Vec<f32> = (0..k * n * 2).map(|x| (x as f32 * 0.11).cos()).collect();
            let lv = View::dense(3, m, k);
            let rv = View { offset: 0, rows: k, cols: n, rs: 1, cs: 2 * k };
            let want = naive(&a, lv, &b, rv);
            let mut out = vec![f32::NAN; m * n];
            // SAFETY (both calls): each view covers exactly its vector, which nothing else touches.
            #[allow(unsafe_code)]
            let mut slots = unsafe { DstSlots::new(out.as_mut_ptr(), View::dense(0, m, n)) };
            product::<Scalar>(&mut slots, &a, lv, &b, rv, false);
            let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&out), bits(&want), "{m}x{k}x{n}");
            // Accumulating into a strided block (the transposed destination) adds the product once.
            let mut t = vec![1.0f32; n * m];
            #[allow(unsafe_code)]
            let mut slots = unsafe { DstSlots::new(t.as_mut_ptr(), View::dense(0, n, m).t()) };
            product::<Scalar>(&mut slots, &a, lv, &b, rv, true);
            for i in 0..m {
                for j in 0..n {
                    assert_eq!(t[j * m + i], 1.0 + want[i * n + j], "{m}x{k}x{n} at ({i}, {j})");
                }
            }
        }
    }
}
