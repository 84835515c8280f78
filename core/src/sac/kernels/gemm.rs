//! A bounds-checked, safe front for the `gemm` crate's strided f32 matrix product.
//!
//! candle's own matmul always allocates and zero-fills a fresh output and cannot accumulate into
//! an existing one or write into a strided block of a larger matrix; the critic's hand-written
//! backward ([`super::critic_nets`]) needs all three. `gemm` is the kernel candle itself calls on
//! the CPU (and in wasm), so the arithmetic is the same; only this thin checked wrapper is ours.
//!
//! [`fresh_blocks`] builds a new buffer from blocks written by separate tasks, none zero-filled
//! first. The kernels cut a product along its rows or columns, never along its inner dimension,
//! and only by the shapes, never by the thread count: so a run is the same on any number of
//! threads. At the paper's sizes a cut product is also the whole one bit for bit; for small
//! blocks gemm may take a dot-product kernel whose rounding differs in the last bit.

use std::mem::MaybeUninit;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};

use super::tasks::{for_each_task, lock};
use super::view::View;

/// `dst = lhs @ rhs`, or `dst += lhs @ rhs` with `accumulate`, on the calling thread (callers
/// parallelise over independent products instead: at the critic's sizes that scales, and
/// splitting one product across threads did not).
///
/// # Panics
/// On shapes that do not chain, a view outside its slice, or a destination view that would write
/// an element twice: all are bugs in the caller, never bad input.
pub fn matmul(dst: &mut [f32], d: View, lhs: &[f32], l: View, rhs: &[f32], r: View, accumulate: bool) {
    assert!(d.rows == l.rows && d.cols == r.cols && l.cols == r.rows, "gemm shapes do not chain");
    assert!(d.fits(dst.len()) && l.fits(lhs.len()) && r.fits(rhs.len()), "gemm view outside its slice");
    assert!(d.injective(), "gemm destination view writes an element twice");
    if d.rows == 0 || d.cols == 0 {
        return;
    }
    #[allow(unsafe_code)]
    // SAFETY: the asserts above keep every element gemm touches, `offset + i*rs + j*cs` for
    // `i < rows`, `j < cols` of each view, inside its slice; `dst` is a unique borrow, so it
    // aliases neither input, and its view is injective (gemm writes each element once).
    unsafe {
        gemm_at(dst.as_mut_ptr().add(d.offset), d, lhs, l, rhs, r, accumulate)
    }
}

/// `lhs @ rhs` as a new dense row-major matrix. gemm writes every element of it without reading
/// any (its `read_dst` off), so the output is never zero-filled first: at the critic's sizes that
/// fill was a pass over several megabytes per product.
///
/// # Panics
/// As [`matmul`].
pub fn matmul_new(lhs: &[f32], l: View, rhs: &[f32], r: View) -> Vec<f32> {
    assert!(l.cols == r.rows, "gemm shapes do not chain");
    assert!(l.fits(lhs.len()) && r.fits(rhs.len()), "gemm view outside its slice");
    let (rows, cols) = (l.rows, r.cols);
    if rows == 0 || cols == 0 || l.cols == 0 {
        // An empty inner dimension is a sum of nothing; gemm need not write it.
        return vec![0.0; rows * cols];
    }
    let mut out = Vec::with_capacity(rows * cols);
    #[allow(unsafe_code)]
    // SAFETY: the asserts keep every input element gemm reads inside its slice; the output has
    // capacity for `rows * cols` elements, which gemm writes densely (column step 1, row step
    // `cols`), each exactly once and none read, as `read_dst` is false and the inner dimension
    // is not empty; only then is the length set, so no uninitialised element is ever seen.
    unsafe {
        gemm_at(out.as_mut_ptr(), View::dense(0, rows, cols), lhs, l, rhs, r, false);
        out.set_len(rows * cols);
    }
    out
}

/// One task's block of a buffer that [`fresh_blocks`] builds, not yet written: its only ways
/// out are [`Fresh::product`], which writes every element with gemm, and [`Fresh::zeroed`].
pub struct Fresh<'a> {
    block: &'a mut [MaybeUninit<f32>],
    written: &'a AtomicBool,
}

impl<'a> Fresh<'a> {
    /// `lhs @ rhs` written densely over the whole block, which must hold exactly its
    /// `l.rows x r.cols` elements; the written block is returned.
    ///
    /// # Panics
    /// As [`matmul`], and when the product's size is not the block's.
    pub fn product(self, lhs: &[f32], l: View, rhs: &[f32], r: View) -> &'a mut [f32] {
        assert!(l.cols == r.rows, "gemm shapes do not chain");
        assert!(l.fits(lhs.len()) && r.fits(rhs.len()), "gemm view outside its slice");
        assert_eq!(l.rows * r.cols, self.block.len(), "a fresh block is not the product's size");
        if l.cols == 0 {
            return self.zeroed();
        }
        let d = View::dense(0, l.rows, r.cols);
        #[allow(unsafe_code)]
        // SAFETY: the asserts keep every input element gemm reads inside its slice; the block
        // holds exactly `rows * cols` elements, which gemm writes densely, each once and none
        // read (`read_dst` off, the inner dimension not empty); so afterwards every element of
        // the block is initialised and may be seen as `f32`.
        unsafe {
            gemm_at(self.block.as_mut_ptr().cast(), d, lhs, l, rhs, r, false);
            self.written.store(true, Ordering::Relaxed);
            &mut *(std::ptr::from_mut(self.block) as *mut [f32])
        }
    }

    /// The block holding `values`, which must be exactly as many as its elements.
    ///
    /// # Panics
    /// When `values` has fewer or more elements than the block.
    pub fn collect(self, values: impl IntoIterator<Item = f32>) -> &'a mut [f32] {
        let mut values = values.into_iter();
        for slot in self.block.iter_mut() {
            slot.write(values.next().expect("fewer values than a fresh block's elements"));
        }
        assert!(values.next().is_none(), "more values than a fresh block's elements");
        self.written.store(true, Ordering::Relaxed);
        #[allow(unsafe_code)]
        // SAFETY: every element was just written.
        unsafe {
            &mut *(std::ptr::from_mut(self.block) as *mut [f32])
        }
    }

    /// The block filled with zeros.
    pub fn zeroed(self) -> &'a mut [f32] {
        self.written.store(true, Ordering::Relaxed);
        self.block.fill(MaybeUninit::new(0.0));
        #[allow(unsafe_code)]
        // SAFETY: every element was just written.
        unsafe {
            &mut *(std::ptr::from_mut(self.block) as *mut [f32])
        }
    }
}

/// A new buffer of consecutive blocks of `lens` elements, block `i` written by the task
/// `fill(i, block)` on the pool. No element is zero-filled first: each block starts as a
/// [`Fresh`], which only a product or an explicit fill turns into numbers.
///
/// # Panics
/// When a task returns without writing its block (a bug in the caller).
pub fn fresh_blocks(lens: &[usize], fill: impl Fn(usize, Fresh<'_>) + Sync) -> Vec<f32> {
    let total: usize = lens.iter().sum();
    let mut out: Vec<f32> = Vec::with_capacity(total);
    let written: Vec<AtomicBool> = lens.iter().map(|_| AtomicBool::new(false)).collect();
    {
        let mut rest = &mut out.spare_capacity_mut()[..total];
        let mut blocks = Vec::with_capacity(lens.len());
        for (&len, written) in lens.iter().zip(&written) {
            let (block, tail) = rest.split_at_mut(len);
            blocks.push(Mutex::new(Some(Fresh { block, written })));
            rest = tail;
        }
        for_each_task(blocks.len(), |i| {
            if let Some(block) = lock(&blocks[i]).take() {
                fill(i, block);
            }
        });
    }
    assert!(written.iter().all(|w| w.load(Ordering::Relaxed)), "a task left its fresh block unwritten");
    #[allow(unsafe_code)]
    // SAFETY: the blocks tile the first `total` elements of the capacity, and every block was
    // written (each `Fresh` sets its flag only once its whole block is initialised).
    unsafe {
        out.set_len(total);
    }
    out
}

/// gemm on one thread: `*dst = lhs @ rhs`, or `+=` with `read_dst`, `dst` pointing at the
/// destination view's first element.
///
/// # Safety
/// Every element of the three views (the destination's from `dst`) must lie inside its
/// allocation, the destination view must be injective and alias neither input, and without
/// `read_dst` its elements need not be initialised.
#[allow(unsafe_code)]
unsafe fn gemm_at(dst: *mut f32, d: View, lhs: &[f32], l: View, rhs: &[f32], r: View, read_dst: bool) {
    #[cfg(feature = "bench")]
    recording::note(recording::Product { d, l, r, accumulate: read_dst });
    // With relaxed SIMD, wasm's products fuse their multiply-adds (`fused.rs`).
    #[cfg(all(target_arch = "wasm32", target_feature = "relaxed-simd"))]
    // SAFETY: the caller's contract above is the slots' own.
    unsafe {
        let mut slots = super::fused::DstSlots::new(dst, d);
        super::fused::product::<super::fused::Relaxed>(&mut slots, lhs, l, rhs, r, read_dst);
    }
    #[cfg(not(all(target_arch = "wasm32", target_feature = "relaxed-simd")))]
    // SAFETY: the caller's contract above is gemm's own.
    unsafe {
        let signed = |x: usize| x as isize;
        gemm::gemm(
            d.rows,
            d.cols,
            l.cols,
            dst,
            signed(d.cs),
            signed(d.rs),
            read_dst,
            lhs.as_ptr().add(l.offset),
            signed(l.cs),
            signed(l.rs),
            rhs.as_ptr().add(r.offset),
            signed(r.cs),
            signed(r.rs),
            if read_dst { 1.0 } else { 0.0 },
            1.0,
            false,
            false,
            false,
            gemm::Parallelism::None,
        );
    }
}

/// Every product gemm runs while a recording is on, with its operands' layouts (`bench` feature
/// only): [`crate::workload::UpdateProducts`] records one update's products to time them alone.
/// Process-wide, so a recording sees the products of every thread, including other work's.
#[cfg(feature = "bench")]
pub(crate) mod recording {
    use std::sync::Mutex;
    use std::sync::atomic::{AtomicBool, Ordering};

    use super::super::tasks::lock;
    use super::View;

    /// One product as it ran: the destination's, the left and the right operand's views (offsets
    /// and strides into their buffers), and whether it added to the destination.
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    pub(crate) struct Product {
        pub d: View,
        pub l: View,
        pub r: View,
        pub accumulate: bool,
    }

    impl Product {
        /// `(m, k, n)`.
        pub(crate) fn shape(&self) -> (usize, usize, usize) {
            (self.d.rows, self.l.cols, self.d.cols)
        }
    }

    static ON: AtomicBool = AtomicBool::new(false);
    static SHAPES: Mutex<Vec<Product>> = Mutex::new(Vec::new());
    /// Held for a whole recording, so that two at once (tests run in parallel) do not clear
    /// or end each other's.
    static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

    /// Runs `f` and returns its result with the shapes of the products run meanwhile.
    pub(crate) fn shapes_of<R>(f: impl FnOnce() -> R) -> (R, Vec<Product>) {
        let _one = lock(&ONE_AT_A_TIME);
        lock(&SHAPES).clear();
        ON.store(true, Ordering::SeqCst);
        let out = f();
        ON.store(false, Ordering::SeqCst);
        (out, std::mem::take(&mut *lock(&SHAPES)))
    }

    pub(super) fn note(product: Product) {
        if ON.load(Ordering::Relaxed) {
            lock(&SHAPES).push(product);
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
                out[i * rv.cols + j] = (0..lv.cols)
                    .map(|k| l[lv.offset + i * lv.rs + k * lv.cs] * r[rv.offset + k * rv.rs + j * rv.cs])
                    .sum();
            }
        }
        out
    }

    #[test]
    fn strided_transposed_and_accumulating_products_match_the_definition() {
        let a: Vec<f32> = (0..24).map(|x| x as f32 * 0.5 - 3.0).collect();
        let b: Vec<f32> = (0..30).map(|x| (x as f32).sin()).collect();
        // lhs: a 3x4 block of a 4x6 matrix starting at column 1; rhs: a transposed 5x4 matrix.
        let lv = View { offset: 1, rows: 3, cols: 4, rs: 6, cs: 1 };
        let rv = View::dense(2, 5, 4).t();
        let expected = naive(&a, lv, &b, rv);
        // dst: the 3x5 block at column 2 of a 3x8 matrix.
        let dv = View { offset: 2, rows: 3, cols: 5, rs: 8, cs: 1 };
        let mut dst = vec![7.0f32; 24];
        matmul(&mut dst, dv, &a, lv, &b, rv, false);
        for i in 0..3 {
            for j in 0..8 {
                let want = if (2..7).contains(&j) { expected[i * 5 + j - 2] } else { 7.0 };
                assert!((dst[i * 8 + j] - want).abs() < 1e-5, "({i}, {j}): {} vs {want}", dst[i * 8 + j]);
            }
        }
        matmul(&mut dst, dv, &a, lv, &b, rv, true);
        for i in 0..3 {
            for j in 2..7 {
                assert!((dst[i * 8 + j] - 2.0 * expected[i * 5 + j - 2]).abs() < 1e-4);
            }
        }
    }

    #[test]
    fn a_new_product_is_the_in_place_one_bit_for_bit() {
        let a: Vec<f32> = (0..24).map(|x| x as f32 * 0.5 - 3.0).collect();
        let b: Vec<f32> = (0..30).map(|x| (x as f32).sin()).collect();
        let (lv, rv) = (View { offset: 1, rows: 3, cols: 4, rs: 6, cs: 1 }, View::dense(2, 5, 4).t());
        let mut dst = vec![f32::NAN; 15];
        matmul(&mut dst, View::dense(0, 3, 5), &a, lv, &b, rv, false);
        let new = matmul_new(&a, lv, &b, rv);
        assert_eq!(
            new.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
            dst.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
        );
        // An empty inner dimension gives zeros.
        assert_eq!(matmul_new(&a, View::dense(0, 2, 0), &b, View::dense(0, 0, 3)), vec![0.0; 6]);
    }

    #[test]
    fn a_product_written_in_row_blocks_is_the_whole_product_bit_for_bit() {
        use super::super::tasks::{block_lens, block_rows};
        let a: Vec<f32> = (0..37 * 11).map(|x| (x as f32 * 0.37).sin()).collect();
        let b: Vec<f32> = (0..11 * 9).map(|x| (x as f32 * 0.11).cos()).collect();
        let whole = matmul_new(&a, View::dense(0, 37, 11), &b, View::dense(0, 11, 9));
        let cut = fresh_blocks(&block_lens(37, 5, 9), |i, block| {
            block.product(&a, View::dense(i * 5 * 11, block_rows(37, 5, i), 11), &b, View::dense(0, 11, 9));
        });
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&cut), bits(&whole));
        let filled = fresh_blocks(&[2, 3], |i, block| {
            if i == 0 {
                block.zeroed();
            } else {
                block.collect([1.0, 2.0, 3.0]);
            }
        });
        assert_eq!(filled, [0.0, 0.0, 1.0, 2.0, 3.0]);
    }

    #[test]
    #[should_panic(expected = "unwritten")]
    fn a_fresh_block_left_unwritten_is_refused() {
        fresh_blocks(&[2, 3], |i, block| {
            if i == 0 {
                block.zeroed();
            }
        });
    }

    #[test]
    #[should_panic(expected = "outside its slice")]
    fn a_view_past_the_end_is_refused() {
        let mut dst = vec![0.0f32; 4];
        matmul(&mut dst, View::dense(0, 2, 2), &[1.0; 4], View::dense(1, 2, 2), &[1.0; 4], View::dense(0, 2, 2), false);
    }
}
