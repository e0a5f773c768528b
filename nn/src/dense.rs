//! One layer's forward pass `out = act(x W + b)` in one pass over the output.
//!
//! The networks here are small (widths 1–256) and evaluated many at a time (hundreds
//! of ensemble members per reward query). For those shapes a general GEMM spends much
//! of its time outside the multiply-adds: it packs both operands on every call, its
//! edge kernels handle the narrow inputs (3–40 features) and outputs (1–32) poorly,
//! and the bias and activation need a second trip through the output. This kernel
//! reads `W` as stored (a 64-column slice of it stays in L1 while a block of rows
//! streams past), keeps a `[rows, 64]` block of sums in registers, and adds the bias
//! and applies the activation before the single store.
//!
//! It is compiled for AVX-512 and for AVX2, each chosen at run time where the CPU has
//! it ([`Isa`]); on the portable copy, and for shapes it does not cover (outputs that
//! are not a multiple of 8 wide; very large layers), [`dense`] falls back to
//! [`matmul`](crate::matmul) accumulating onto the bias, then
//! [`Activation::forward`]. Both sum each output in the same order (from the bias,
//! one multiply-add per input in order), so they agree bit for bit.
#![allow(unsafe_code)]

use crate::activation::relu;
use crate::gemm::{fits, matmul_on};
use crate::{Activation, Isa, NnError, Trans};

/// Rows of `x` handled per pass over `W`'s column blocks (bounds the rows' working
/// set to `[ROW_CHUNK, k]`, L2-resident, while a column block of `W` stays in L1).
const ROW_CHUNK: usize = 192;

/// Largest `k · n` the kernel takes: beyond it `W` does not stay in cache and the
/// packing GEMM wins.
const MAX_WEIGHTS: usize = 512 * 512;

/// `out [rows, n] = act(x [rows, k] · w [k, n] + b [n])`, all row-major.
///
/// Lays `w` out for the kernel on every call (a copy of `k · n` floats, small next to
/// the `rows · k · n` multiply-adds of a training batch); a network evaluated many
/// times with the same weights keeps a [`DenseLayer`] instead.
///
/// # Panics
/// If a buffer is shorter than its shape (a programming error in this crate; callers
/// size buffers from the network's shape).
#[allow(clippy::too_many_arguments)]
pub fn dense(
    x: &[f32],
    rows: usize,
    w: &[f32],
    k: usize,
    n: usize,
    b: &[f32],
    act: Activation,
    out: &mut [f32],
) {
    dense_on(Isa::active(), x, rows, w, k, n, b, act, out);
}

/// [`dense`] on a given copy of the kernels (which must be [`Isa::supported`]).
#[allow(clippy::too_many_arguments)]
pub(crate) fn dense_on(
    isa: Isa,
    x: &[f32],
    rows: usize,
    w: &[f32],
    k: usize,
    n: usize,
    b: &[f32],
    act: Activation,
    out: &mut [f32],
) {
    assert!(
        isa.supported(),
        "dense: {} is not supported here",
        isa.name()
    );
    check(x, rows, w, k, n, b, out);
    if n == 0 {
        return;
    }
    if !kernel(isa, k, n) {
        return dense_fallback(isa, x, rows, w, k, n, b, act, out);
    }
    if single_panel(isa, n) {
        // SAFETY: `kernel` checked that `isa` has a fused kernel (and callers pass a
        // supported `isa`); `check` bounds every access; a single column block's
        // panel is `w` itself.
        return unsafe { fused::dense(isa, x, rows, w, k, n, b, act, out, &[]) };
    }
    let mut panels = PANELS.take();
    pack(isa, &w[..k * n], n, &mut panels);
    // SAFETY: as above; `panels` holds `w` in `isa`'s panel layout.
    unsafe { fused::dense(isa, x, rows, &panels, k, n, b, act, out, &[]) };
    PANELS.set(panels);
}

thread_local! {
    /// [`dense`]'s reusable panel buffer.
    static PANELS: std::cell::RefCell<Vec<f32>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// A layer `x → act(x W + b)` with its weights laid out once for the kernel: what a
/// frozen network (a served reward ensemble) evaluates many times.
#[derive(Debug, Clone, PartialEq)]
pub struct DenseLayer {
    k: usize,
    n: usize,
    act: Activation,
    /// `W` in panel layout where the kernel runs, else as given (`[k, n]`).
    w: Vec<f32>,
    b: Vec<f32>,
}

impl DenseLayer {
    /// The layer of `w` (`[k, n]`, row-major) and `b` (`[n]`).
    pub fn new(w: &[f32], k: usize, n: usize, b: &[f32], act: Activation) -> Result<Self, NnError> {
        if k.checked_mul(n) != Some(w.len()) || b.len() != n || k == 0 || n == 0 {
            return Err(NnError::Shape(format!(
                "dense layer [{k}, {n}] with {} weights and {} biases",
                w.len(),
                b.len()
            )));
        }
        let mut packed = Vec::new();
        let isa = Isa::active();
        if kernel(isa, k, n) {
            pack(isa, w, n, &mut packed);
        } else {
            packed.extend_from_slice(w);
        }
        Ok(Self {
            k,
            n,
            act,
            w: packed,
            b: b.to_vec(),
        })
    }

    /// Input width `k`.
    pub fn input_dim(&self) -> usize {
        self.k
    }

    /// Output width `n`.
    pub fn output_dim(&self) -> usize {
        self.n
    }

    /// The weights as the kernel reads them (for a caller's `next`).
    pub fn weights(&self) -> &[f32] {
        &self.w
    }

    /// `out [rows, n] = act(x [rows, k] W + b)`; `next` is memory the caller reads
    /// right after (the next layer's [`DenseLayer::weights`]), pulled into L2 while
    /// this layer computes (`&[]` for none).
    ///
    /// # Panics
    /// If `x` or `out` is shorter than its shape.
    pub fn forward(&self, x: &[f32], rows: usize, out: &mut [f32], next: &[f32]) {
        let (k, n) = (self.k, self.n);
        check(x, rows, &self.w, k, n, &self.b, out);
        let isa = Isa::active();
        if kernel(isa, k, n) {
            // SAFETY: `kernel` checked that the active copy (which the CPU runs) has a
            // fused kernel; `check` bounds every access; `w` was packed by `new` for
            // it (the active copy is fixed for the process).
            unsafe { fused::dense(isa, x, rows, &self.w, k, n, &self.b, self.act, out, next) };
        } else {
            dense_fallback(isa, x, rows, &self.w, k, n, &self.b, self.act, out);
        }
    }
}

/// Bounds every access of the kernels (which check nothing themselves), with
/// checked products ([`fits`]).
fn check(x: &[f32], rows: usize, w: &[f32], k: usize, n: usize, b: &[f32], out: &[f32]) {
    assert!(
        fits(x.len(), rows, k) && fits(w.len(), k, n) && b.len() >= n && fits(out.len(), rows, n),
        "dense: buffer too small"
    );
}

/// Whether the fused kernel runs a `[k, n]` layer on copy `isa`. (A one-output layer
/// goes to the fallback, which is wide in the rows there.)
fn kernel(isa: Isa, k: usize, n: usize) -> bool {
    matches!(isa, Isa::Avx512 | Isa::Avx2)
        && k > 0
        && n > 0
        && n.is_multiple_of(8)
        && k.checked_mul(n).is_some_and(|s| s <= MAX_WEIGHTS)
}

/// The column blocks `(first column, width)` of an `n`-wide output (`n` a multiple of
/// 8) on copy `isa`, as wide as its registers hold: AVX-512 64 while they fit (6 rows
/// of 4 registers of sums), then 32, 16, 8; AVX2 (16 registers of 8 lanes) 16 (6 rows
/// of 2), then 8.
fn blocks_of(isa: Isa, n: usize) -> impl Iterator<Item = (usize, usize)> {
    let widths: &[usize] = if isa == Isa::Avx512 {
        &[64, 32, 16, 8]
    } else {
        &[16, 8]
    };
    let mut c0 = 0;
    std::iter::from_fn(move || {
        let c = widths.iter().copied().find(|&c| n - c0 >= c)?;
        c0 += c;
        Some((c0 - c, c))
    })
}

/// Whether `n` columns are one block on copy `isa`, whose panel is `W` itself.
fn single_panel(isa: Isa, n: usize) -> bool {
    blocks_of(isa, n).count() == 1
}

/// `w` (`[k, n]`) in panel layout: each column block `(c0, c)` as one contiguous
/// `[k, c]` panel starting at `c0 · k`. Read in place, `W`'s rows (a power-of-two
/// stride apart) map to a few L1 sets and evict each other.
fn pack(isa: Isa, w: &[f32], n: usize, into: &mut Vec<f32>) {
    into.clear();
    for (c0, c) in blocks_of(isa, n) {
        for row in w.chunks_exact(n) {
            into.extend_from_slice(&row[c0..c0 + c]);
        }
    }
}

/// The general path: the bias in every row, a GEMM accumulating onto it (each sum
/// from the bias, in the kernel's order), then the activation.
#[allow(clippy::too_many_arguments)]
fn dense_fallback(
    isa: Isa,
    x: &[f32],
    rows: usize,
    w: &[f32],
    k: usize,
    n: usize,
    b: &[f32],
    act: Activation,
    out: &mut [f32],
) {
    let out = &mut out[..rows * n];
    for row in out.chunks_exact_mut(n) {
        row.copy_from_slice(&b[..n]);
    }
    matmul_on(isa, out, x, Trans::No, w, Trans::No, rows, k, n, true);
    act.forward(out);
}

#[cfg(target_arch = "x86_64")]
mod fused {
    //! The kernel, written as plain loops over fixed-size blocks: compiled with
    //! AVX-512 (or AVX2) enabled, each `[f32; 16]` (or `[f32; 8]`) piece of a block's
    //! row becomes one register and the multiply-adds become `vfmadd`.
    use super::blocks_of;
    use crate::{Activation, Isa};

    /// See [`super::dense`]. Safety: `isa` is AVX-512 or AVX2 and the CPU runs it, and
    /// the buffers hold their shapes (`x [rows, k]`, `w [k, n]` in `isa`'s panel
    /// layout, `b [n]`, `out [rows, n]`); `n` is a multiple of 8. `next` is prefetched
    /// into L2 along the way.
    #[allow(clippy::too_many_arguments)]
    pub(super) unsafe fn dense(
        isa: Isa,
        x: &[f32],
        rows: usize,
        w: &[f32],
        k: usize,
        n: usize,
        b: &[f32],
        act: Activation,
        out: &mut [f32],
        next: &[f32],
    ) {
        let (x, w, b, out) = (x.as_ptr(), w.as_ptr(), b.as_ptr(), out.as_mut_ptr());
        // `next` in equal parts, one per pass over a column block.
        let passes = rows.div_ceil(super::ROW_CHUNK) * blocks_of(isa, n).count();
        let mut parts = next.chunks(next.len().div_ceil(passes.max(1)).max(1));
        for r0 in (0..rows).step_by(super::ROW_CHUNK) {
            let r1 = (r0 + super::ROW_CHUNK).min(rows);
            for (c0, c) in blocks_of(isa, n) {
                let pf = Prefetch::new(parts.next().unwrap_or(&[]));
                // SAFETY: rows r0..r1 and columns c0..c0 + c are inside the shapes the
                // caller guarantees; the panel of block c0 starts at c0 · k; the CPU
                // runs `isa`, whose copies these are.
                unsafe {
                    let p = w.add(c0 * k);
                    let f = match (isa, c) {
                        (Isa::Avx512, 64) => avx512_6x64,
                        (Isa::Avx512, 32) => avx512_4x32,
                        (Isa::Avx512, 16) => avx512_8x16,
                        (Isa::Avx512, _) => avx512_8x8,
                        (_, 16) => avx2_6x16,
                        (_, _) => avx2_8x8,
                    };
                    f(x, r0, r1, p, k, n, c0, b, act, out, pf)
                }
            }
        }
    }

    /// Cache lines to pull into L2 while a kernel computes: the weights the caller
    /// reads next. Read cold, each panel's first pass over the rows would wait on
    /// memory (an ensemble's weights, 245 kB per DARL member, are far larger than L2);
    /// a few prefetches per block of rows hide that behind the multiply-adds.
    struct Prefetch {
        at: *const u8,
        end: *const u8,
    }

    impl Prefetch {
        const LINE: usize = 64;

        fn new(mem: &[f32]) -> Self {
            let r = mem.as_ptr_range();
            Self {
                at: r.start.cast(),
                end: r.end.cast(),
            }
        }

        /// Lines left (`at` may have passed `end` by less than a line).
        fn lines(&self) -> usize {
            (self.end as usize)
                .saturating_sub(self.at as usize)
                .div_ceil(Self::LINE)
        }

        /// Prefetches the next `lines` lines (fewer at the end).
        #[inline(always)]
        fn issue(&mut self, lines: usize) {
            use std::arch::x86_64::{_MM_HINT_T1, _mm_prefetch};
            for _ in 0..lines {
                if self.at >= self.end {
                    return;
                }
                // SAFETY: a prefetch never faults; `at` stays inside `mem` or one line
                // past its end (`wrapping_add`).
                unsafe { _mm_prefetch::<_MM_HINT_T1>(self.at.cast()) };
                self.at = self.at.wrapping_add(Self::LINE);
            }
        }

        fn issue_all(mut self) {
            self.issue(self.lines());
        }
    }

    // [`blocks`] of one shape for one instruction set (its safety, and the CPU runs
    // the instruction set). Not inlined: each block shape gets its own register
    // allocation (inlined together, the sums spill).
    macro_rules! copy {
        ($feature:literal, $name:ident, $r:literal, $c:literal) => {
            #[inline(never)]
            #[target_feature(enable = $feature)]
            #[allow(clippy::too_many_arguments)]
            unsafe fn $name(
                x: *const f32,
                r0: usize,
                r1: usize,
                panel: *const f32,
                k: usize,
                n: usize,
                c0: usize,
                b: *const f32,
                act: Activation,
                out: *mut f32,
                pf: Prefetch,
            ) {
                // SAFETY: the caller's contract.
                unsafe { blocks::<$r, $c>(x, r0, r1, panel, k, n, c0, b, act, out, pf) }
            }
        };
    }
    copy!("avx512f,fma", avx512_6x64, 6, 64);
    copy!("avx512f,fma", avx512_4x32, 4, 32);
    copy!("avx512f,fma", avx512_8x16, 8, 16);
    copy!("avx512f,fma", avx512_8x8, 8, 8);
    copy!("avx2,fma", avx2_6x16, 6, 16);
    copy!("avx2,fma", avx2_8x8, 8, 8);

    /// Columns `c0..c0 + C` of rows `r0..r1`, `R` rows at a time (then one at a time);
    /// `panel` is the `[k, C]` panel of those columns.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    unsafe fn blocks<const R: usize, const C: usize>(
        x: *const f32,
        r0: usize,
        r1: usize,
        panel: *const f32,
        k: usize,
        n: usize,
        c0: usize,
        b: *const f32,
        act: Activation,
        out: *mut f32,
        mut pf: Prefetch,
    ) {
        let per_block = pf.lines().div_ceil(((r1 - r0) / R).max(1));
        let mut r = r0;
        // A block of `$rows` rows from row `r`.
        macro_rules! rows {
            ($rows:tt) => {
                block::<$rows, C>(
                    x.add(r * k),
                    panel,
                    k,
                    n,
                    b.add(c0),
                    act,
                    out.add(r * n + c0),
                )
            };
        }
        // SAFETY: see `dense`.
        unsafe {
            while r1 - r >= R {
                pf.issue(per_block);
                rows!(R);
                r += R;
            }
            pf.issue_all();
            // The last rows two at a time where possible: a one-row block has too
            // few independent sums to hide the multiply-add latency.
            while R > 2 && r1 - r >= 2 {
                rows!(2);
                r += 2;
            }
            while r < r1 {
                rows!(1);
                r += 1;
            }
        }
    }

    /// One `[R, C]` block of the output: `x` at its first row (row stride `k`), `w` the
    /// block's `[k, C]` panel, `b` and `out` at its first column (`out`'s row stride `n`).
    #[inline(always)]
    unsafe fn block<const R: usize, const C: usize>(
        x: *const f32,
        w: *const f32,
        k: usize,
        n: usize,
        b: *const f32,
        act: Activation,
        out: *mut f32,
    ) {
        let mut acc = [[0.0f32; C]; R];
        // SAFETY: see `dense`.
        unsafe {
            for row in acc.iter_mut() {
                for (c, a) in row.iter_mut().enumerate() {
                    *a = *b.add(c);
                }
            }
            for p in 0..k {
                let wp = w.add(p * C);
                let mut wv = [0.0f32; C];
                for (c, v) in wv.iter_mut().enumerate() {
                    *v = *wp.add(c);
                }
                for (r, row) in acc.iter_mut().enumerate() {
                    let xv = *x.add(r * k + p);
                    for (a, &v) in row.iter_mut().zip(&wv) {
                        *a = xv.mul_add(v, *a);
                    }
                }
            }
            // ReLU as each sum is stored; the others on the stored block (still in
            // L1), so that no call takes the accumulators' address (which would keep
            // them in memory through the loop above). Not a separate pass over
            // `acc` before the store: for AVX-512 LLVM vectorized that pass over the
            // 6 × 64 and 8 × 16 blocks as gathers and scatters through the stack,
            // which made the layer 2-8× slower (`darl bench layers`).
            let relu = act == Activation::Relu;
            for (r, row) in acc.iter().enumerate() {
                for (c, &a) in row.iter().enumerate() {
                    *out.add(r * n + c) = if relu { super::relu(a) } else { a };
                }
            }
            if !matches!(act, Activation::Relu | Activation::Linear) {
                for r in 0..R {
                    act.forward(std::slice::from_raw_parts_mut(out.add(r * n), C));
                }
            }
        }
    }
}

#[cfg(not(target_arch = "x86_64"))]
mod fused {
    //! No kernel off x86-64: [`super::kernel`] is false there, so this is never called.
    use crate::{Activation, Isa};

    #[allow(clippy::too_many_arguments)]
    pub(super) unsafe fn dense(
        _: Isa,
        _: &[f32],
        _: usize,
        _: &[f32],
        _: usize,
        _: usize,
        _: &[f32],
        _: Activation,
        _: &mut [f32],
        _: &[f32],
    ) {
        unreachable!("the dense kernel runs only where `kernel` detected it")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The order the module promises: each output from its bias, one `mul_add` per
    /// input in order.
    fn chain(x: &[f32], rows: usize, w: &[f32], k: usize, n: usize, b: &[f32]) -> Vec<f32> {
        let mut y = vec![0.0f32; rows * n];
        for r in 0..rows {
            for j in 0..n {
                y[r * n + j] = (0..k).fold(b[j], |v, p| x[r * k + p].mul_add(w[p * n + j], v));
            }
        }
        y
    }

    /// Every copy of the kernels this CPU runs, fused or fallback, gives the chain's
    /// numbers bit for bit (and so does [`DenseLayer`], on the active copy).
    #[test]
    fn every_copy_matches_the_chain_for_every_shape_and_activation() {
        // Rows around the block sizes and the row chunk; widths through every column
        // block and both fallbacks (n = 3 is not covered, 520·520 is too large).
        for &(rows, k, n) in &[
            (1, 1, 1),
            (5, 3, 8),
            (7, 11, 128),
            (130, 128, 32),
            (193, 40, 128),
            (9, 128, 1),
            (4, 17, 1),
            (33, 5, 120),
            (6, 64, 3),
            (3, 520, 520),
            (0, 4, 16),
        ] {
            let x: Vec<f32> = (0..rows * k).map(|i| (i as f32 * 0.37).sin()).collect();
            let w: Vec<f32> = (0..k * n).map(|i| (i as f32 * 0.71).cos() * 0.3).collect();
            let b: Vec<f32> = (0..n).map(|j| j as f32 * 0.01 - 0.2).collect();
            let lin = chain(&x, rows, &w, k, n, &b);
            for act in [
                Activation::Relu,
                Activation::Tanh,
                Activation::Sigmoid,
                Activation::Linear,
            ] {
                let mut want = lin.clone();
                act.forward(&mut want);
                let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                for isa in Isa::ALL.into_iter().filter(|i| i.supported()) {
                    let mut got = vec![f32::NAN; rows * n];
                    dense_on(isa, &x, rows, &w, k, n, &b, act, &mut got);
                    assert_eq!(bits(&got), bits(&want), "{rows}x{k}x{n} {act:?} {isa:?}");
                }
                // `next`, what the layer prefetches: not a whole number of lines.
                let next = vec![0.0f32; 1000];
                let mut frozen = vec![f32::NAN; rows * n];
                DenseLayer::new(&w, k, n, &b, act).expect("layer").forward(
                    &x,
                    rows,
                    &mut frozen,
                    &next,
                );
                assert_eq!(
                    bits(&frozen),
                    bits(&want),
                    "{rows}x{k}x{n} {act:?}: DenseLayer"
                );
            }
        }
    }

    #[test]
    fn a_layer_of_the_wrong_shape_is_refused() {
        assert!(DenseLayer::new(&[1.0; 6], 2, 3, &[0.0; 3], Activation::Relu).is_ok());
        assert!(DenseLayer::new(&[1.0; 5], 2, 3, &[0.0; 3], Activation::Relu).is_err());
        assert!(DenseLayer::new(&[1.0; 6], 2, 3, &[0.0; 2], Activation::Relu).is_err());
        assert!(DenseLayer::new(&[], 0, 3, &[0.0; 3], Activation::Relu).is_err());
        // k · n wraps to 0 = w.len(): refused, not a layer whose kernel reads past `w`.
        assert!(DenseLayer::new(&[], 1 << 61, 8, &[0.0; 8], Activation::Relu).is_err());
    }

    #[test]
    #[should_panic(expected = "dense: buffer too small")]
    fn a_shape_whose_size_wraps_is_refused() {
        let mut out = [0.0f32; 64];
        dense(
            &[],
            8,
            &[],
            1 << 61,
            8,
            &[0.0; 8],
            Activation::Relu,
            &mut out,
        );
    }

    #[test]
    fn zero_outputs_or_rows_write_nothing() {
        let mut out = [7.0f32; 4];
        dense(&[1.0; 6], 2, &[], 3, 0, &[], Activation::Relu, &mut out);
        dense(
            &[],
            0,
            &[1.0; 24],
            3,
            8,
            &[0.0; 8],
            Activation::Relu,
            &mut out,
        );
        assert_eq!(out, [7.0; 4]);
    }

    /// Signed zeros, infinities and subnormals through every copy: ReLU gives +0.0 for
    /// -0.0 on each (a zero bias of either sign with all-zero inputs makes exact
    /// zeros), and the rest is the chain's. Outputs past the shape stay untouched.
    #[test]
    fn every_copy_agrees_on_zeros_infinities_and_subnormals() {
        let (rows, k, n) = (7, 5, 24);
        let special = [0.0, -0.0, f32::INFINITY, f32::MIN_POSITIVE / 4.0, -1.5, 2.0];
        let mut x: Vec<f32> = (0..rows * k).map(|i| special[i % special.len()]).collect();
        x[..k].fill(0.0); // the first row: every product a zero
        let w: Vec<f32> = (0..k * n)
            .map(|i| special[(i * 5 + 1) % special.len()] * 0.5)
            .collect();
        let b: Vec<f32> = (0..n)
            .map(|j| if j % 2 == 0 { -0.0 } else { 0.0 })
            .collect();
        let lin = chain(&x, rows, &w, k, n, &b);
        for act in [Activation::Relu, Activation::Linear] {
            let mut want = lin.clone();
            act.forward(&mut want);
            if act == Activation::Relu {
                assert!(want.iter().all(|v| v.is_nan() || v.is_sign_positive()));
            }
            let bits = |v: &[f32]| {
                v.iter()
                    .map(|x| if x.is_nan() { u32::MAX } else { x.to_bits() })
                    .collect::<Vec<_>>()
            };
            for isa in Isa::ALL.into_iter().filter(|i| i.supported()) {
                let mut got = vec![42.0f32; rows * n + 5];
                dense_on(isa, &x, rows, &w, k, n, &b, act, &mut got);
                assert_eq!(bits(&got[..rows * n]), bits(&want), "{act:?} {isa:?}");
                assert_eq!(
                    got[rows * n..],
                    [42.0; 5],
                    "{act:?} {isa:?}: past the shape"
                );
            }
        }
    }
}
